/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::fluidDrives::meanVelocity

Description
    A constant mean flow rate, as OpenFOAM's meanVelocityForce: a uniform
    driving pressure gradient adjusted at every pressure correction so that
    the mean superficial velocity eps_f U along Ubar's direction equals |Ubar|.
    The gradient is printed each step; the acceleration it gives the fluid is
    flowDir*gradP (m/s^2).

    \verbatim
    meanVelocityCoeffs
    {
        Ubar        (0.1 0 0);  // m/s, mean superficial velocity
        relaxation  1;          // optional, default 1
    }
    \endverbatim

\*---------------------------------------------------------------------------*/

#ifndef fluidDrives_meanVelocity_H
#define fluidDrives_meanVelocity_H

#include "fluidDrive.H"

namespace Foam
{
namespace fluidDrives
{

class meanVelocity : public fluidDrive
{
    const vector Ubar_;
    const vector flowDir_;
    const scalar relaxation_;

    //- Gradient (m/s^2) before and the increment of the current step
    scalar gradP0_;
    scalar dGradP_;

    //- 1/A of the momentum equation, kept for the corrections
    scalarField rA_;

public:

    TypeName("meanVelocity");

    meanVelocity(const fvMesh& mesh, const dictionary& coeffs);

    vector acceleration() const
    {
        return flowDir_*(gradP0_ + dGradP_);
    }

    void constrain(const fvVectorMatrix& UEqn);

    void correct(volVectorField& U, const volScalarField& epsf);
};

} // End namespace fluidDrives
} // End namespace Foam

#endif
