/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::fluidDrives::wave

Description
    The oscillatory flow of the paper's Eqs. 7-8: a free stream
        u(t) = u1 sin(w t) - u2 cos(2 w t),  w = 2 pi / period,
    along `direction`, driven by the uniform pressure gradient
        -grad(p_drive)/rho_f = du/dt = u1 w cos(w t) + 2 u2 w sin(2 w t).
    Start the flow from U = u(0) = -u2 along `direction`: from rest the drive
    would keep a spurious steady current of u2.

    \verbatim
    waveCoeffs
    {
        u1          1.06;       // m/s
        u2          0.22;       // m/s
        period      5;          // s
        direction   (1 0 0);
    }
    \endverbatim

\*---------------------------------------------------------------------------*/

#ifndef fluidDrives_wave_H
#define fluidDrives_wave_H

#include "fluidDrive.H"

namespace Foam
{
namespace fluidDrives
{

class wave : public fluidDrive
{
    const scalar u1_;
    const scalar u2_;
    const scalar period_;
    const vector direction_;

    scalar omega() const;

public:

    TypeName("wave");

    wave(const fvMesh& mesh, const dictionary& coeffs);

    //- Free-stream velocity u(t) (m/s)
    scalar freeStream(const scalar t) const;

    vector acceleration() const;

    //- A uniform start must be u(t0) along direction, or it keeps the difference as a steady current
    void checkInitial(const volVectorField& U, const volScalarField& epsf) const;
};

} // End namespace fluidDrives
} // End namespace Foam

#endif
