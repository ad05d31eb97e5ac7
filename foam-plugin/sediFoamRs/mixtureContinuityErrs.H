// Continuity errors of the locally averaged equations: div(eps_f phi +
// eps_s phiS), as OpenFOAM's continuityErrs.H reports them for phi.
{
    const volScalarField contErr(fvc::div(epsff*phi + epssf*phiS));

    const scalar sumLocalContErr = runTime.deltaTValue()*
        mag(contErr)().weightedAverage(mesh.V()).value();

    const scalar globalContErr = runTime.deltaTValue()*
        contErr.weightedAverage(mesh.V()).value();
    cumulativeContErr += globalContErr;

    Info<< "time step continuity errors (eps_f U + eps_s Us) : sum local = "
        << sumLocalContErr
        << ", global = " << globalContErr
        << ", cumulative = " << cumulativeContErr
        << endl;
}
