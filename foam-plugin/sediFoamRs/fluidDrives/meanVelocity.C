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
    fluidDrive(mesh, coeffs, {"Ubar", "direction", "flux", "relaxation"}),
    Ubar_(coeffs.get<vector>("Ubar")),
    flowDir_(normalised(coeffs.getOrDefault<vector>("direction", Ubar_))),
    UbarDir_(Ubar_ & flowDir_),
    mixture_(readFlux(coeffs)),
    relaxation_(coeffs.getOrDefault<scalar>("relaxation", 1)),
    gradP0_(0),
    dGradP_(0),
    rA_(mesh.nCells(), 0)
{
    if (mag(flowDir_) < 0.5)
    {
        FatalIOErrorInFunction(coeffs)
            << "Ubar is zero: give the flow direction with 'direction'"
            << exit(FatalIOError);
    }
    if (mag(Ubar_ - UbarDir_*flowDir_) > 1e-12*mag(Ubar_))
    {
        FatalIOErrorInFunction(coeffs)
            << "Ubar " << Ubar_ << " is not along direction " << flowDir_
            << exit(FatalIOError);
    }
    if (relaxation_ <= 0 || relaxation_ > 1)
    {
        FatalIOErrorInFunction(coeffs)
            << "relaxation must be in (0, 1]; got " << relaxation_
            << exit(FatalIOError);
    }
}


bool Foam::fluidDrives::meanVelocity::readFlux(const dictionary& coeffs)
{
    const word flux(coeffs.getOrDefault<word>("flux", "fluid"));
    if (flux != "fluid" && flux != "mixture")
    {
        FatalIOErrorInFunction(coeffs)
            << "flux must be fluid or mixture, not " << flux
            << exit(FatalIOError);
    }
    return flux == "mixture";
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
    scalar Umean = gSum(e*(U.primitiveField() & flowDir_)*V)/volume;
    if (mixture_)
    {
        // The solid flux is fixed over the fluid's step: the particles' last
        // coupling
        const volScalarField& epss = mesh_.lookupObject<volScalarField>("epss");
        const volVectorField& Us = mesh_.lookupObject<volVectorField>("Us");
        Umean +=
            gSum(epss.primitiveField()*(Us.primitiveField() & flowDir_)*V)
           /volume;
    }

    // The increment that brings the mean to Ubar (the correction of U below
    // changes the superficial mean by eps_f rA dGradP)
    const scalar eRAave = gSum(e*rA_*V)/volume;
    dGradP_ = relaxation_*(UbarDir_ - Umean)/max(eRAave, rAave*SMALL);

    U.primitiveFieldRef() += flowDir_*rA_*dGradP_;
    U.correctBoundaryConditions();

    Info<< "meanVelocity drive: uncorrected mean " << Umean
        << " m/s, gradient " << gradP0_ + dGradP_ << " m/s^2" << endl;
}
