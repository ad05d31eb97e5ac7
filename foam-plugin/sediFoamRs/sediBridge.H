/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::sediBridge

Description
    The solver's side of the coupling: owns the sedibridge handle, hands it the
    coupling dictionary (constant/cloudProperties), the fluid properties and
    the mesh, and exchanges particles and forces once per CFD step.

    Every bridge failure becomes a FatalError carrying the bridge's message,
    which names the file, the entry or the particle at fault.

\*---------------------------------------------------------------------------*/

#ifndef sediBridge_H
#define sediBridge_H

#include "fvMesh.H"
#include "volFields.H"
#include "dictionary.H"

#include "sedibridge.h"

namespace Foam
{

class sediBridge
{
    const fvMesh& mesh_;
    SediBridge* handle_;

    //- The fluid density (kg/m^3): the bridge gets the pressure gradient in
    //  Pa/m from the solver's kinematic p
    const scalar rhoFluid_;

    //- The fluid velocity at the last coupling step, for the fluid's
    //  acceleration DU/Dt (added mass). Written at the write times and read
    //  back from the start time's folder, so that a restart continues the
    //  acceleration; without it (a new run) the first step's is U & grad(U)
    volVectorField ULast_;

    //- Turn a failed status into a FatalError with the bridge's message
    void check(SediStatus status, const char* what);

    //- Stop with a FatalError: an input error's message (which names its
    //  file and entry), or another's with the bridge call `what`
    void fail(const std::string& message, bool inputError, const char* what);

    void destroy();

    //- Hand the bridge the mesh: as a graph (for the averaging) and as
    //  polyhedra (for locating the particles)
    void setMesh();

    // No copy
    sediBridge(const sediBridge&) = delete;
    void operator=(const sediBridge&) = delete;

public:

    //- Create the bridge, pass it every entry of cloudDict, the fluid
    //  density rhoFluid (kg/m^3) and viscosity nu (m^2/s) and the mesh,
    //  then open LAMMPS and run the case's input script
    sediBridge
    (
        const fvMesh& mesh,
        const dictionary& cloudDict,
        const scalar rhoFluid,
        const scalar nu
    );

    //- Close LAMMPS (and MPI, in a serial run)
    ~sediBridge();

    //- DEM sub-steps per CFD step (0 for a prescribed bed)
    label substeps();

    //- Take the time's deltaT as the CFD step from now on: the DEM
    //  sub-steps per CFD step are re-derived (an error names controlDict's
    //  deltaT if it is not a whole number of DEM steps). Before every step.
    void setTimeStep(const Time& runTime);

    //- The CFD step to take under adjustTimeStep for the step dtWanted (s)
    //  that the Courant number allows: the most whole DEM steps within it
    //  (at least one), ending on the write times of writeControl
    //  adjustableRunTime
    scalar adjustedTimeStep(const Time& runTime, const scalar dtWanted);

    //- The drive's acceleration -grad(p_drive)/rho_f (m/s^2) for the next
    //  coupling step: the particles' pressure-gradient force
    void setDriveAcceleration(const vector& a);

    //- Couple the particles at time t (s) to the fluid and the kinematic
    //  pressure p: the bridge routes the particles to the ranks holding their
    //  cells, averages them and computes their forces from the cell velocity
    //  reconstructed from the superficial fluxes, reconstruct(eps_f phi)/eps_f
    //  (next to inlets and bed surfaces, where the drag coefficient jumps,
    //  the momentum solution's cell value U departs from the fluxes; the
    //  fluxes hold the mixture's continuity), grad(U), rho_f grad(p) and
    //  DU/Dt = (U - U_last)/dt + (U & grad(U)), and the turbulence model's k
    //  and epsilon (the eddies of turbulentDispersion; zero when laminar); set
    //  fParticle to their reaction on the fluid (N/m^3)
    void couple
    (
        const scalar t,
        const volVectorField& U,
        const surfaceScalarField& phi,
        const volScalarField& epsf,
        const volScalarField& p,
        const volScalarField& k,
        const volScalarField& epsilon,
        volVectorField& fParticle
    );

    //- After the fluid step: the pressure p it solved for, for the particles'
    //  pressure-gradient force under particlePressureGradTheta > 0 (the bridge
    //  then hands the step's forces to LAMMPS; nothing to do otherwise)
    void pressureForce(const volScalarField& p);

    //- The particle phase as cell fields, from the fluid velocity U: solid
    //  fraction epss, solid velocity Us, drag coefficient Kd (1/s) and drag
    //  velocity Ud: the fluid gets -Kd (U - Ud). Boundary values follow the
    //  patch types.
    void cellFields
    (
        const volVectorField& U,
        volScalarField& epss,
        volVectorField& Us,
        volScalarField& Kd,
        volVectorField& Ud
    );

    //- Run LAMMPS over the sub-steps of one CFD step; with shown (the write
    //  times and the last step) its output of the run is shown under
    //  cloudProperties lammpsOutput writeTimes
    void evolve(bool shown);

    //- At a write time: LAMMPS's restart (lammpsRestart/<time>) and a snapshot
    //  (grains, contacts, fluid fields) in postProcessing/snapshots
    void write(const volVectorField& U, const volScalarField& p);

    //- Add wall time the solver spent on a part of the step
    void addTime(SediTimer part, scalar seconds);

    //- Print where the wall time went so far (slowest rank), and write it
    //  to postProcessing/timing at simulated time t. Collective.
    void reportTiming(const scalar t);
};

} // End namespace Foam

#endif
