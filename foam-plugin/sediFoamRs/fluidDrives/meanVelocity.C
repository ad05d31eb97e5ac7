/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "meanVelocity.H"
#include "addToRunTimeSelectionTable.H"

namespace Foam
{
namespace fluidDrives
{
    defineTypeNameAndDebug(meanVelocity, 0);
    addToRunTimeSelectionTable(fluidDrive, meanVelocity, dictionary);
}
}


Foam::fluidDrives::meanVelocity::meanVelocity
(
    const fvMesh& mesh,
    const dictionary& coeffs
)
:
    fluidDrive(mesh, coeffs, {"Ubar", "relaxation"}),
    Ubar_(coeffs.get<vector>("Ubar")),
    flowDir_(Ubar_/max(mag(Ubar_), VSMALL)),
    relaxation_(coeffs.getOrDefault<scalar>("relaxation", 1)),
    gradP0_(0),
    dGradP_(0),
    rA_(mesh.nCells(), 0)
{
    if (mag(Ubar_) < VSMALL || relaxation_ <= 0 || relaxation_ > 1)
    {
        FatalIOErrorInFunction(coeffs)
            << "Ubar must be non-zero and relaxation in (0, 1]; got Ubar "
            << Ubar_ << ", relaxation " << relaxation_ << exit(FatalIOError);
    }
}


void Foam::fluidDrives::meanVelocity::constrain(const fvVectorMatrix& UEqn)
{
    rA_ = 1.0/UEqn.A();
    gradP0_ += dGradP_;
    dGradP_ = 0;
}


void Foam::fluidDrives::meanVelocity::correct
(
    volVectorField& U,
    const volScalarField& epsf
)
{
    const scalarField& V = mesh_.V();
    const scalarField& e = epsf.primitiveField();
    const scalar volume = gSum(V);
    const scalar rAave = gSum(rA_*V)/volume;
    const scalar Umean = gSum(e*(U.primitiveField() & flowDir_)*V)/volume;

    // The increment that brings the mean to |Ubar| (the correction of U
    // below changes the superficial mean by eps_f rA dGradP)
    const scalar eRAave = gSum(e*rA_*V)/volume;
    dGradP_ = relaxation_*(mag(Ubar_) - Umean)/max(eRAave, rAave*SMALL);

    U.primitiveFieldRef() += flowDir_*rA_*dGradP_;
    U.correctBoundaryConditions();

    Info<< "meanVelocity drive: uncorrected mean " << Umean
        << " m/s, gradient " << gradP0_ + dGradP_ << " m/s^2" << endl;
}
