Info<< "Reading field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

#include "createPhi.H"


label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, piso.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());


singlePhaseTransportModel laminarTransport(U, phi);

// Fluid density (kg/m^3), SediFoam's keyword, and the kinematic viscosity
// (m^2/s) that the closures use.
const dimensionedScalar rhob
(
    physicalEntry
    (
        laminarTransport, "rhob", dimDensity,
        "the fluid density in kg/m^3, e.g. rhob 1000;"
    )
);
// (the transport model has read and checked nu already)
const dimensionedScalar nu("nu", dimViscosity, laminarTransport);

autoPtr<incompressible::turbulenceModel> turbulence
(
    incompressible::turbulenceModel::New(U, phi, laminarTransport)
);

// The coupling dictionary; without it the run has no particles
IOobject cloudPropertiesIO
(
    "cloudProperties",
    runTime.constant(),
    mesh,
    IOobject::MUST_READ,
    IOobject::NO_WRITE
);
const bool particles = optionalDictionary(cloudPropertiesIO);
if (!particles)
{
    Info<< "No constant/cloudProperties: a fluid-only run\n" << endl;
}

// Solid and fluid volume fractions, eps_s and eps_f = 1 - eps_s, and the
// solid phase's velocity and flux: zero where there are no particles
volScalarField epss
(
    IOobject
    (
        "epss",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar(dimless, Zero),
    zeroGradientFvPatchScalarField::typeName
);

volScalarField epsf
(
    IOobject
    (
        "epsf",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    1 - epss
);
// Keep the old-time levels: d(eps_f)/dt enters the momentum equation (a
// restart reads them, epsf_0, with epsf, to continue the run as it was)
epsf.oldTime();

volVectorField Us
(
    IOobject
    (
        "Us",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedVector(dimVelocity, Zero),
    zeroGradientFvPatchVectorField::typeName
);

surfaceScalarField phiS("phiS", fvc::flux(Us));

// The implicit part of the particles' drag: the fluid gets -Kd (U - Ud), Kd
// the drag coefficient per unit volume and fluid density (1/s), treated
// implicitly in U. For LAMMPS's particles Ud is U at the coupling (the term
// only stabilises the explicit reaction fParticle), for a prescribed bed the
// bed's velocity (zero).
volScalarField Kd
(
    IOobject
    (
        "Kd",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar(dimless/dimTime, Zero),
    zeroGradientFvPatchScalarField::typeName
);

volVectorField Ud
(
    IOobject
    (
        "Ud",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::NO_WRITE
    ),
    mesh,
    dimensionedVector(dimVelocity, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// What drives the flow (constant/driveProperties; none if it is absent)
autoPtr<fluidDrive> drive(fluidDrive::New(mesh));
drive->checkInitial(U, epsf);

// The particles' reaction on the fluid (N/m^3), from the bridge. Its
// boundary values are the cells' (zero gradient), as those of Kd and Ud: the
// forces' face flux at a boundary (UEqn.H) then balances, as inside.
volVectorField fParticle
(
    IOobject
    (
        "fParticle",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedVector(dimForce/dimVolume, Zero),
    zeroGradientFvPatchVectorField::typeName
);

#include "createMRF.H"
#include "createFvOptions.H"
