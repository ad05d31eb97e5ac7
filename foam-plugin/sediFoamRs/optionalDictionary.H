/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Description
    An optional dictionary of the case (constant/cloudProperties,
    constant/driveProperties): absent, the run goes without it; present, it
    must be one OpenFOAM reads. A file that is there but empty, or has no
    FoamFile header, or another class, would otherwise read as absent, and
    the run would go on without its particles or its drive.

\*---------------------------------------------------------------------------*/

#ifndef optionalDictionary_H
#define optionalDictionary_H

#include "IOdictionary.H"

namespace Foam
{

//- True if the dictionary of io is there with its header, false if there is
//  no such file; a FatalError if the file is there but unreadable as a
//  dictionary
inline bool optionalDictionary(IOobject& io)
{
    if (io.typeHeaderOk<IOdictionary>(true, true, false))
    {
        return true;
    }
    if (!typeFilePath<IOdictionary>(io).empty())
    {
        // Without a header, OpenFOAM's reader leaves the class at IOobject
        const word& found = io.headerClassName();
        FatalErrorInFunction
            << io.instance()/io.name()
            << " is there but is not a dictionary OpenFOAM reads: "
            << "it needs a FoamFile header of class dictionary"
            << (found.empty() || found == IOobject::typeName
                ? word(" (it is empty, or has none)")
                : word(" (its class is " + found + ")"))
            << ". Remove the file to run without it." << exit(FatalError);
    }
    return false;
}

} // End namespace Foam

#endif
