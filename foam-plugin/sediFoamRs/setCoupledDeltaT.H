// The CFD step of the coming step under adjustTimeStep, as OpenFOAM's
// setDeltaT.H: to the Courant number maxCo (reduced at once, increased by at
// most 20% a step) and at most maxDeltaT; with LAMMPS, rounded down to whole
// DEM steps (at least one), and ending on each write time of writeControl
// adjustableRunTime (Time's own adjustment would not keep whole DEM steps).
if (adjustTimeStep)
{
    const scalar maxDeltaTFact = maxCo/(CoNum + SMALL);
    const scalar deltaTFact =
        min(min(maxDeltaTFact, 1.0 + 0.1*maxDeltaTFact), 1.2);
    const scalar dtWanted = min(deltaTFact*runTime.deltaTValue(), maxDeltaT);

    if (bridge.valid() && bridge->substeps() > 0)
    {
        runTime.setDeltaT(bridge->adjustedTimeStep(runTime, dtWanted), false);
    }
    else
    {
        runTime.setDeltaT(dtWanted);
    }

    Info<< "deltaT = " << runTime.deltaTValue() << endl;
}
