/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "pressureGradient.H"
#include "addToRunTimeSelectionTable.H"
#include "IOdictionary.H"

namespace Foam
{
namespace fluidDrives
{
    defineTypeNameAndDebug(pressureGradient, 0);
    addToRunTimeSelectionTable(fluidDrive, pressureGradient, dictionary);
}
}


Foam::fluidDrives::pressureGradient::pressureGradient
(
    const fvMesh& mesh,
    const dictionary& coeffs
)
:
    fluidDrive(mesh, coeffs, {"gradP"}),
    acceleration_(Zero)
{
    const IOdictionary& transport =
        mesh.lookupObject<IOdictionary>("transportProperties");
    const dimensionedScalar rhob("rhob", dimDensity, transport);
    acceleration_ = -coeffs.get<vector>("gradP")/rhob.value();
}
