/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::fluidDrives::meanVelocity

Description
    A constant mean flow rate, as OpenFOAM's meanVelocityForce: a uniform
    driving pressure gradient adjusted at every pressure correction so that
    the mean volume flux along a direction equals Ubar's component there.
    The flux is the fluid's, eps_f U (a channel), or the mixture's,
    eps_f U + eps_s U_s (batch settling in a periodic box: flux mixture and
    Ubar zero hold the mixture at rest, and the drive then carries the
    suspension's buoyant weight). The gradient is printed each step; the
    acceleration it gives the fluid is direction*gradP (m/s^2).

    \verbatim
    meanVelocityCoeffs
    {
        Ubar        (0.1 0 0);  // m/s, mean superficial velocity
        direction   (1 0 0);    // optional, default Ubar's; needed if Ubar is 0
        flux        fluid;      // optional: fluid (default) or mixture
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
    const scalar UbarDir_;
    const bool mixture_;
    const scalar relaxation_;

    //- Gradient (m/s^2) before and the increment of the current step
    scalar gradP0_;
    scalar dGradP_;

    //- 1/A of the momentum equation, kept for the corrections
    scalarField rA_;

    //- Whether the flux held is the mixture's (from the 'flux' entry)
    static bool readFlux(const dictionary& coeffs);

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
