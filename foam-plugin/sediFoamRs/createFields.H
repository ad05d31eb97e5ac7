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
const dimensionedScalar rhob("rhob", dimDensity, laminarTransport);
const dimensionedScalar nu("nu", dimViscosity, laminarTransport);

autoPtr<incompressible::turbulenceModel> turbulence
(
    incompressible::turbulenceModel::New(U, phi, laminarTransport)
);

Info<< "Reading cloudProperties\n" << endl;
IOdictionary cloudProperties
(
    IOobject
    (
        "cloudProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    )
);

// The particles' reaction on the fluid (N/m^3), from the bridge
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
    dimensionedVector(dimForce/dimVolume, Zero)
);

#include "createMRF.H"
#include "createFvOptions.H"
