/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::fluidDrives::pressureGradient

Description
    A constant driving pressure gradient gradP (Pa/m); the fluid accelerates
    along -gradP: -grad(p_drive)/rho_f = -gradP/rhob.

    \verbatim
    pressureGradientCoeffs
    {
        gradP       (-1 0 0);   // Pa/m
    }
    \endverbatim

\*---------------------------------------------------------------------------*/

#ifndef fluidDrives_pressureGradient_H
#define fluidDrives_pressureGradient_H

#include "fluidDrive.H"

namespace Foam
{
namespace fluidDrives
{

class pressureGradient : public fluidDrive
{
    vector acceleration_;

public:

    TypeName("pressureGradient");

    pressureGradient(const fvMesh& mesh, const dictionary& coeffs);

    vector acceleration() const
    {
        return acceleration_;
    }
};

} // End namespace fluidDrives
} // End namespace Foam

#endif
