// Pressure correction for the mixture's continuity,
//   div(eps_f phi + eps_s phiS) = 0,
// with the fluid flux phi = phiHbyA - eps_f rAU snGrad(p) |Sf|, phiHbyA
// carrying the explicit forces' flux phiForces (UEqn.H):
//   laplacian(eps_f^2 rAU, p) = div(eps_f phiHbyA + eps_s phiS).
// The flux's time-derivative correction carries eps_f, as the time derivative
// of the momentum equation does (as in DPMFoam): without it, steady flows
// with strong drag keep the cell velocity apart from the face flux.

// rAU, rAUf and phiForces come from UEqn.H: neither the matrix nor the forces
// change over the correctors.
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));
surfaceScalarField phiHbyA
(
    "phiHbyA",
    fvc::flux(HbyA)
  + MRF.zeroFilter(epsff*rAUf*fvc::ddtCorr(U, phi))
);

MRF.makeRelative(phiHbyA);

adjustPhi(phiHbyA, U, p);

phiHbyA += phiForces;

// fixedFluxPressure patches: the gradient that gives the boundary flux of U,
// phi = phiHbyA - eps_f rAU snGrad(p) |Sf|
constrainPressure(p, U, phiHbyA, surfaceScalarField(epsff*rAUf), MRF);

// Non-orthogonal pressure corrector loop
while (piso.correctNonOrthogonal())
{
    fvScalarMatrix pEqn
    (
        fvm::laplacian(sqr(epsff)*rAUf, p)
     == fvc::div(epsff*phiHbyA + epssf*phiS)
    );

    pEqn.setReference(pRefCell, pRefValue);

    pEqn.solve(mesh.solver(p.select(piso.finalInnerIter())));

    if (piso.finalNonOrthogonalIter())
    {
        phi = phiHbyA - pEqn.flux()/epsff;

        // The cell velocity from the face fluxes of the forces and the
        // pressure, as DPMFoam does
        U = HbyA + rAU*fvc::reconstruct((phiForces - pEqn.flux()/epsff)/rAUf);
        U.correctBoundaryConditions();
    }
}

#include "mixtureContinuityErrs.H"

drive->correct(U, epsf);
fvOptions.correct(U);
