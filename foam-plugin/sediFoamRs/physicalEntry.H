/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Description
    A positive physical constant of a dictionary, read as dimensionedScalar
    reads it (value, [dimensions] value, or name [dimensions] value), with an
    error that names the file, the entry and what it must be: OpenFOAM's own
    reader answers `rhob water;` with "attempt to read beyond EOF".

\*---------------------------------------------------------------------------*/

#ifndef physicalEntry_H
#define physicalEntry_H

#include "dimensionedScalar.H"
#include "IOdictionary.H"

namespace Foam
{

inline dimensionedScalar positivePhysicalEntry
(
    const IOdictionary& dict,
    const word& name,
    const dimensionSet& dims,
    const char* what
)
{
    const entry* e = dict.findEntry(name, keyType::LITERAL);
    bool number = false;
    if (e && e->isStream())
    {
        for (const token& t : e->stream())
        {
            number = number || t.isNumber();
        }
    }
    if (!number)
    {
        FatalIOErrorInFunction(dict)
            << (dict.instance()/dict.name()).c_str() << ": entry '" << name << "': "
            << (e ? "has no number" : "is missing") << "; expected " << what
            << exit(FatalIOError);
    }
    const dimensionedScalar value(name, dims, dict);
    if (value.value() <= 0)
    {
        FatalIOErrorInFunction(dict)
            << (dict.instance()/dict.name()).c_str() << ": entry '" << name << "': "
            << value.value() << " is not positive; expected " << what
            << exit(FatalIOError);
    }
    return value;
}

} // End namespace Foam

#endif
