// The locally averaged momentum equation (paper Eq. 2) in the fluid velocity
// U, per unit fluid density:
//   d(eps_f U)/dt + div(eps_f phi U) - U (d(eps_f)/dt + div(eps_f phi))
//     + eps_f div(R)
//   = -eps_f grad(p) + eps_f a_drive - Kd (U - Ud) + f_particles/rho_f
// The U (...) term makes the transport advective, so that it vanishes with
// the mixture's continuity; with eps_f = 1 the equation is pisoFoam's.

MRF.correctBoundaryVelocity(U);

const surfaceScalarField epsfPhi("epsfPhi", epsff*phi);

fvVectorMatrix UEqn
(
    fvm::ddt(epsf, U) + fvm::div(epsfPhi, U)
  - fvm::Sp(fvc::ddt(epsf) + fvc::div(epsfPhi), U)
  + MRF.DDt(epsf, U)
  + epsf()*turbulence->divDevReff(U)
 ==
    epsf*dimensionedVector("aDrive", dimAcceleration, drive->acceleration())
  - fvm::Sp(Kd, U) + Kd*Ud
  + fParticle/rhob
  + fvOptions(U)
);

UEqn.relax();

fvOptions.constrain(UEqn);
drive->constrain(UEqn);

if (piso.momentumPredictor())
{
    solve(UEqn == -epsf*fvc::grad(p));

    fvOptions.correct(U);
}
