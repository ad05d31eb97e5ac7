// Progress of the run: simulated time and the share of the case's time span
// done, CFD steps per second of wall time in this sitting and the wall time
// left at that rate.
{
    const scalar wall = wallClock.elapsedTime();
    const scalar rate = stepsDone/max(wall, SMALL);
    const scalar stepsLeft =
        (runTime.endTime().value() - runTime.value())/runTime.deltaTValue();
    Info<< "Progress: t = " << runTime.value() << " s of "
        << runTime.endTime().value() << " s ("
        << label(0.5 + 100*(runTime.value() - caseStartTime)
           /max(runTime.endTime().value() - caseStartTime, SMALL))
        << "%), " << rate << " CFD steps/s, about "
        << label(0.5 + max(stepsLeft, 0)/max(rate, SMALL)) << " s left" << nl << endl;
}
