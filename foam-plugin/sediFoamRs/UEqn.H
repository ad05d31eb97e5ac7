// The locally averaged momentum equation (paper Eq. 2) in the fluid velocity
// U, per unit fluid density:
//   d(eps_f U)/dt + div(eps_f phi U) - U (d(eps_f)/dt + div(eps_f phi))
//     + eps_f div(R)
//   = -eps_f grad(p) + eps_f a_drive - Kd (U - Ud) + f_particles/rho_f
// The U (...) term makes the transport advective, so that it vanishes with
// the mixture's continuity; with eps_f = 1 the equation is pisoFoam's.

// The explicit forces go to the faces, as DPMFoam's phicForces: the pressure
// equation then balances them at the boundaries too (fixedFluxPressure sets
// the boundary gradient that carries them), so that next to an inlet the
// cell velocity keeps to the face flux even under strong drag.

MRF.correctBoundaryVelocity(U);

const surfaceScalarField epsfPhi("epsfPhi", epsff*phi);

fvVectorMatrix UEqn
(
    fvm::ddt(epsf, U) + fvm::div(epsfPhi, U)
  - fvm::Sp(fvc::ddt(epsf) + fvc::div(epsfPhi), U)
  + MRF.DDt(epsf, U)
  + epsf()*turbulence->divDevReff(U)
  + fvm::Sp(Kd, U)
 ==
    fvOptions(U)
);

UEqn.relax();

fvOptions.constrain(UEqn);
drive->constrain(UEqn);

// The explicit forces per unit fluid density (m/s^2): the drive, the drag's
// explicit part and the particles' reaction
const volVectorField forces
(
    "forces",
    epsf*dimensionedVector("aDrive", dimAcceleration, drive->acceleration())
  + Kd*Ud
  + fParticle/rhob
);

const volScalarField rAU(1.0/UEqn.A());
const surfaceScalarField rAUf("rAUf", fvc::interpolate(rAU));
const surfaceScalarField phiForces("phiForces", fvc::flux(rAU*forces));

if (piso.momentumPredictor())
{
    solve
    (
        UEqn
     ==
        fvc::reconstruct(phiForces/rAUf - epsff*fvc::snGrad(p)*mesh.magSf())
    );

    fvOptions.correct(U);
}
