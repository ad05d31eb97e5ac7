/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Description
    A physical constant of a dictionary (a file read as IOdictionary, or a
    sub-dictionary such as an fvOption's coeffs), read as dimensionedScalar
    reads it (value, [dimensions] value, or name [dimensions] value), with an
    error that names the dictionary, the entry and what it must be: OpenFOAM's
    own reader answers `rhob water;` with "attempt to read beyond EOF", and
    dictionary::getCheck a word with "wrong token type".

\*---------------------------------------------------------------------------*/

#ifndef physicalEntry_H
#define physicalEntry_H

#include "dimensionedScalar.H"
#include "dictionary.H"

namespace Foam
{

//- The values an entry may take
enum class physicalBound { positive, nonNegative };

//- Entry `name` of `dict`, required; `what` says what it is, with an example
inline dimensionedScalar physicalEntry
(
    const dictionary& dict,
    const word& name,
    const dimensionSet& dims,
    const char* what,
    const physicalBound bound = physicalBound::positive
)
{
    // dictionary::name() is the file's path, with ".sub" for each level
    // of a sub-dictionary
    const char* where = dict.name().c_str();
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
            << where << ": entry '" << name << "': "
            << (e ? "has no number" : "is missing") << "; expected " << what
            << exit(FatalIOError);
    }
    const dimensionedScalar value(name, dims, dict);
    const bool positive = bound == physicalBound::positive;
    if (value.value() < 0 || (positive && value.value() == 0))
    {
        FatalIOErrorInFunction(dict)
            << where << ": entry '" << name << "': " << value.value()
            << (positive ? " is not positive" : " is negative")
            << "; expected " << what << exit(FatalIOError);
    }
    return value;
}


//- Entry `name` of `dict`, or `deflt` (in `dims`) when the entry is absent
inline dimensionedScalar physicalEntryOrDefault
(
    const dictionary& dict,
    const word& name,
    const dimensionSet& dims,
    const scalar deflt,
    const char* what,
    const physicalBound bound = physicalBound::positive
)
{
    return dict.found(name, keyType::LITERAL)
        ? physicalEntry(dict, name, dims, what, bound)
        : dimensionedScalar(name, dims, deflt);
}

} // End namespace Foam

#endif
