/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "wave.H"
#include "addToRunTimeSelectionTable.H"
#include "mathematicalConstants.H"

namespace Foam
{
namespace fluidDrives
{
    defineTypeNameAndDebug(wave, 0);
    addToRunTimeSelectionTable(fluidDrive, wave, dictionary);
}
}


Foam::fluidDrives::wave::wave(const fvMesh& mesh, const dictionary& coeffs)
:
    fluidDrive(mesh, coeffs, {"u1", "u2", "period", "direction"}),
    u1_(coeffs.get<scalar>("u1")),
    u2_(coeffs.get<scalar>("u2")),
    period_(coeffs.get<scalar>("period")),
    direction_(coeffs.get<vector>("direction"))
{
    if (period_ <= 0 || mag(direction_) < SMALL)
    {
        FatalIOErrorInFunction(coeffs)
            << "period must be positive (s) and direction non-zero; got period "
            << period_ << ", direction " << direction_ << exit(FatalIOError);
    }
}


Foam::scalar Foam::fluidDrives::wave::omega() const
{
    return constant::mathematical::twoPi/period_;
}


Foam::scalar Foam::fluidDrives::wave::freeStream(const scalar t) const
{
    return u1_*sin(omega()*t) - u2_*cos(2*omega()*t);
}


Foam::vector Foam::fluidDrives::wave::acceleration() const
{
    const scalar w = omega();
    const scalar t = mesh_.time().value();
    return (u1_*w*cos(w*t) + 2*u2_*w*sin(2*w*t))*direction_/mag(direction_);
}


void Foam::fluidDrives::wave::checkInitial
(
    const volVectorField& U,
    const volScalarField& epsf
) const
{
    const vector dir(direction_/mag(direction_));
    const scalarField ux(U.primitiveField() & dir);
    // Only a uniform start is checked: a developed one (a precursor's boundary layer, a restart) carries the
    // layer's deficit, so its mean is not the free stream's and the check could not tell a current from it.
    if (gMax(ux) - gMin(ux) > SMALL*max(scalar(1), gMax(mag(ux))))
    {
        return;
    }
    const scalar mean =
        gSum((epsf.primitiveField()*ux)*mesh_.V())/gSum(epsf.primitiveField()*mesh_.V());
    const scalar expected = freeStream(mesh_.time().value());
    if (mag(mean - expected) > 0.01*max(mag(u1_), mag(u2_)))
    {
        WarningInFunction
            << "the initial mean velocity along " << dir << " is " << mean
            << " m/s but the wave's free stream is u(t0) = " << expected
            << " m/s; the difference will persist as a steady current" << endl;
    }
}
