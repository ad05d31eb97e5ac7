/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Application
    sediFoamRs

Description
    Transient solver for an incompressible fluid carrying discrete particles
    that LAMMPS moves, coupled through the sedibridge library: the locally
    averaged equations (paper Eq. 2) in the fluid fractions eps_f = epsf and
    eps_s = epss, PISO, any incompressible turbulence model (laminar, LES
    kEqn, ...), a driving pressure gradient (constant/driveProperties), and
    the particles averaged onto the mesh by the bridge: epss, Us, and their
    drag as an explicit force with an implicit stabilisation.

    One CFD step:
      1. the bridge routes the particles at t_n from their LAMMPS ranks to
         the ranks whose cells hold them, finds their cells, averages them
         onto the mesh, computes their forces from the fluid the solver hands
         over (U from the fluxes, grad(U), grad(p), DU/Dt), returns the
         particle phase and its reaction on the fluid, and sends the forces
         back to fix fluid/drag;
      2. PISO advances the fluid to t_n+1 with that source;
      3. LAMMPS runs the DEM sub-steps to t_n+1 with the forces held.

    The CFD step is controlDict's deltaT, a whole number of LAMMPS's
    timestep; with adjustTimeStep yes it follows maxCo (and maxDeltaT) as in
    pimpleFoam, rounded down to whole DEM steps, and with writeControl
    adjustableRunTime the steps end on the write times.

    The coupling is set in constant/cloudProperties (without it the run has
    no particles and needs no LAMMPS); the fluid density
    (rhob) and viscosity (nu) in constant/transportProperties.

\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "singlePhaseTransportModel.H"
#include "turbulentTransportModel.H"
#include "pisoControl.H"
#include "fvOptions.H"
#include "clockTime.H"
#include <chrono>
#include "sediBridge.H"
#include "fluidDrive.H"
#include "optionalDictionary.H"
#include "physicalEntry.H"
#include "runLock.H"
#include "wallFvPatch.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Transient solver for an incompressible fluid with discrete particles"
        " moved by LAMMPS (CFD-DEM), PISO algorithm."
    );

    #include "postProcess.H"

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    const runLock lock(runTime);  // before any output is opened
    #include "createMesh.H"
    #include "createControl.H"
    #include "createTimeControls.H"
    #include "createFields.H"
    #include "initContinuityErrs.H"

    turbulence->validate();

    // (endTime at the start time is a run of no steps: a finished run started again)
    if (runTime.endTime().value() < runTime.startTime().value())
    {
        FatalErrorInFunction
            << "system/controlDict: endTime " << runTime.endTime().value()
            << " is before the start time " << runTime.startTime().value()
            << ": there is nothing to run" << exit(FatalError);
    }

    // The bridge is destroyed before args, so LAMMPS closes before MPI ends.
    autoPtr<sediBridge> bridge;
    if (particles)
    {
        Info<< "Reading cloudProperties\n" << endl;
        const IOdictionary cloudProperties(cloudPropertiesIO);
        bridge.reset
        (
            new sediBridge(mesh, cloudProperties, rhob.value(), nu.value())
        );
        #include "updateParticleFields.H"
    }

    // * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

    Info<< "\nStarting time loop\n" << endl;

    clockTime wallClock;
    // The case's start (controlDict's startTime), not this sitting's: a run
    // continued from a later time shows the share of the whole case done
    const scalar caseStartTime =
        runTime.controlDict().getOrDefault<scalar>("startTime", 0);
    label stepsDone = 0;

    while (runTime.run())
    {
        #include "readTimeControls.H"
        #include "CourantNo.H"
        #include "setCoupledDeltaT.H"

        ++runTime;

        Info<< "Time = " << runTime.timeName() << nl << endl;

        // The run's last step, whether or not it is a write time: progress
        // and LAMMPS's output are shown at both
        const bool lastStep =
            runTime.value() > runTime.endTime().value() - 0.5*runTime.deltaTValue();

        // Particles and fluid at the start of the step
        if (bridge.valid())
        {
            bridge->setTimeStep(runTime);
            bridge->setDriveAcceleration(drive->acceleration());
            bridge->couple
            (
                runTime.value() - runTime.deltaTValue(),
                U,
                phi,
                epsf,
                p,
                turbulence->k(),
                turbulence->epsilon(),
                fParticle
            );
            #include "updateParticleFields.H"
        }

        // Face values of the volume fractions for this step
        const surfaceScalarField epsff("epsff", fvc::interpolate(epsf));
        const surfaceScalarField epssf("epssf", 1 - epsff);

        const auto cfdStart = std::chrono::steady_clock::now();

        // Pressure-velocity PISO corrector
        {
            #include "UEqn.H"

            // --- PISO loop
            while (piso.correct())
            {
                #include "pEqn.H"
            }
        }

        laminarTransport.correct();
        turbulence->correct();
        const double cfdSeconds = std::chrono::duration<double>
        (
            std::chrono::steady_clock::now() - cfdStart
        ).count();

        if (bridge.valid())
        {
            bridge->addTime(SEDI_TIMER_CFD, cfdSeconds);
            bridge->pressureForce(p);
            bridge->evolve(runTime.writeTime() || lastStep);
        }
        ++stepsDone;

        runTime.write();
        if (bridge.valid() && runTime.writeTime())
        {
            bridge->write(U, p);
        }

        runTime.printExecutionTime(Info);

        if (runTime.writeTime() || lastStep)
        {
            #include "reportProgress.H"
            if (bridge.valid())
            {
                bridge->reportTiming(runTime.value());
            }
        }
    }

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
