/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "sediBridge.H"
#include "OStringStream.H"
#include "Time.H"
#include "surfaceFields.H"
#include "fvcGrad.H"
#include "fvcReconstruct.H"
#include "surfaceInterpolate.H"
#include "cyclicFvPatch.H"
#include "processorFvPatch.H"
#include "processorCyclicPolyPatch.H"
#include "emptyPolyPatch.H"

#include <charconv>
#include <vector>

// * * * * * * * * * * * * * * * Local Functions * * * * * * * * * * * * * * //

namespace
{

// The text of a dictionary entry for the bridge: its tokens separated by
// blanks, numbers in the shortest form that reads back to the same double.
std::string entryText(const Foam::entry& e)
{
    if (e.isDict())
    {
        return "{ }";
    }
    std::string text;
    for (const Foam::token& tok : e.stream())
    {
        if (!text.empty())
        {
            text += ' ';
        }
        if (tok.isNumber())
        {
            char buf[32];
            const auto res = std::to_chars(buf, buf + sizeof(buf), double(tok.number()));
            text.append(buf, res.ptr);
        }
        else
        {
            Foam::OStringStream os;
            os << tok;
            text += os.str();
        }
    }
    return text;
}

} // End anonymous namespace

// * * * * * * * * * * * * * Private Member Functions  * * * * * * * * * * * //

void Foam::sediBridge::destroy()
{
    if (handle_)
    {
        SediBridge* h = handle_;
        handle_ = nullptr;
        if (sedi_bridge_destroy(h) != SEDI_STATUS_OK)
        {
            WarningInFunction << "sedibridge: " << sedi_last_error() << endl;
        }
    }
}


void Foam::sediBridge::setMesh()
{
    // The mesh as a graph: cells, the faces between two cells of this rank
    // (internal faces and cyclic pairs, once each), and the processor faces.
    // Walls and other boundaries are zero-flux for the averaging.
    const labelUList& own = mesh_.owner();
    const labelUList& nei = mesh_.neighbour();
    const surfaceScalarField& deltaCoeffs = mesh_.deltaCoeffs();
    const surfaceScalarField& magSf = mesh_.magSf();
    const surfaceVectorField& Sf = mesh_.Sf();

    std::vector<int32_t> owners, neighbours;
    std::vector<double> coeffs, normals;
    auto addFace = [&](label a, label b, scalar coeff, const vector& n)
    {
        if (a == b)
        {
            return;   // a cyclic of one cell's width: no flux between a cell and itself
        }
        owners.push_back(int32_t(a));
        neighbours.push_back(int32_t(b));
        coeffs.push_back(coeff);
        normals.insert(normals.end(), {n.x(), n.y(), n.z()});
    };
    forAll(own, facei)
    {
        addFace
        (
            own[facei], nei[facei],
            magSf[facei]*deltaCoeffs[facei], Sf[facei]/magSf[facei]
        );
    }

    std::vector<int32_t> procRanks, procCells;
    std::vector<double> procCoeffs, procNormals;
    forAll(mesh_.boundary(), patchi)
    {
        const fvPatch& patch = mesh_.boundary()[patchi];
        const labelUList& faceCells = patch.faceCells();
        const scalarField& dc = deltaCoeffs.boundaryField()[patchi];
        const vectorField nf(patch.nf());
        if (isA<processorFvPatch>(patch))
        {
            const label rank =
                refCast<const processorFvPatch>(patch).neighbProcNo();
            forAll(faceCells, i)
            {
                procRanks.push_back(int32_t(rank));
                procCells.push_back(int32_t(faceCells[i]));
                procCoeffs.push_back(patch.magSf()[i]*dc[i]);
                procNormals.insert(procNormals.end(), {nf[i].x(), nf[i].y(), nf[i].z()});
            }
        }
        else if (isA<cyclicFvPatch>(patch))
        {
            const cyclicFvPatch& cyclic = refCast<const cyclicFvPatch>(patch);
            if (cyclic.owner())
            {
                const labelUList& other = cyclic.neighbFvPatch().faceCells();
                forAll(faceCells, i)
                {
                    addFace
                    (
                        faceCells[i], other[i],
                        patch.magSf()[i]*dc[i], nf[i]
                    );
                }
            }
        }
        else if (!isA<emptyPolyPatch>(patch.patch()))
        {
            // walls, inlets, outlets: by name, for cloudProperties outletPatches
            const std::vector<int32_t> cells(faceCells.begin(), faceCells.end());
            check
            (
                sedi_bridge_add_patch
                (
                    handle_, patch.name().c_str(), int32_t(cells.size()), cells.data()
                ),
                "patches"
            );
        }
    }

    // The cells as polyhedra, for locating the particles: every face, with
    // neighbour -1 on boundaries (processor faces included)
    const pointField& points = mesh_.points();
    const faceList& faces = mesh_.faces();
    std::vector<int32_t> offsets(1, 0), vertices, faceOwner, faceNeighbour;
    forAll(faces, facei)
    {
        for (const label v : faces[facei])
        {
            vertices.push_back(int32_t(v));
        }
        offsets.push_back(int32_t(vertices.size()));
        faceOwner.push_back(int32_t(mesh_.faceOwner()[facei]));
        faceNeighbour.push_back
        (
            facei < mesh_.nInternalFaces()
          ? int32_t(mesh_.faceNeighbour()[facei]) : -1
        );
    }
    check
    (
        sedi_bridge_set_polymesh
        (
            handle_,
            int32_t(points.size()),
            reinterpret_cast<const double*>(points.cdata()),
            int32_t(faces.size()),
            offsets.data(), vertices.data(),
            faceOwner.data(), faceNeighbour.data()
        ),
        "cells"
    );

    // The directions in which cyclic patches make the mesh periodic, over all
    // ranks (a cyclic split between ranks is a processorCyclic patch on each):
    // the bridge checks them against LAMMPS's periodic box
    // (2 for an empty direction: the mesh is 2-D there, and LAMMPS's box may be
    // anything)
    const polyBoundaryMesh& patches = mesh_.boundaryMesh();
    List<vector> cyclicNormals(patches.size(), Zero);
    List<vector> emptyNormals(patches.size(), Zero);
    forAll(patches, patchi)
    {
        const polyPatch& pp = patches[patchi];
        if (isA<emptyPolyPatch>(pp) && pp.size())
        {
            emptyNormals[patchi] = cmptMag(pp.faceAreas()[0]/mag(pp.faceAreas()[0]));
        }
        label cyclici = -1;
        if (isA<processorCyclicPolyPatch>(pp))
        {
            cyclici = refCast<const processorCyclicPolyPatch>(pp).referPatchID();
        }
        else if (isA<cyclicPolyPatch>(pp) && !isA<processorPolyPatch>(pp))
        {
            cyclici = patchi;
        }
        if (cyclici >= 0 && pp.size())
        {
            cyclicNormals[cyclici] = cmptMag(pp.faceAreas()[0]/mag(pp.faceAreas()[0]));
        }
    }
    int32_t periodic[3] = {0, 0, 0};
    forAll(emptyNormals, patchi)
    {
        const vector n = returnReduce(emptyNormals[patchi], maxOp<vector>());
        for (direction d = 0; d < 3; ++d)
        {
            if (n[d] > 1 - 1e-6)
            {
                periodic[d] = 2;
            }
        }
    }
    forAll(cyclicNormals, patchi)
    {
        // (the same global patches, in the same order, on every rank)
        const vector n = returnReduce(cyclicNormals[patchi], maxOp<vector>());
        if (mag(n) == 0)
        {
            continue;
        }
        direction axis = 0;
        for (direction d = 1; d < 3; ++d)
        {
            if (n[d] > n[axis])
            {
                axis = d;
            }
        }
        if (n[axis] < 1 - 1e-6)
        {
            FatalErrorInFunction
                << "cyclic patch " << patches[patchi].name() << " is not normal to"
                << " an axis (its normal " << n << "): the grains' periodic box"
                << " in LAMMPS is orthogonal" << exit(FatalError);
        }
        periodic[axis] = 1;
    }
    check(sedi_bridge_set_periodic(handle_, periodic), "periodicity");

    const scalarField& V = mesh_.V();
    const vectorField& C = mesh_.C().primitiveField();
    check
    (
        sedi_bridge_set_mesh
        (
            handle_,
            int32_t(V.size()), V.cdata(),
            reinterpret_cast<const double*>(C.cdata()),
            int32_t(owners.size()), owners.data(), neighbours.data(),
            coeffs.data(), normals.data(),
            int32_t(procRanks.size()), procRanks.data(), procCells.data(),
            procCoeffs.data(), procNormals.data()
        ),
        "mesh"
    );
}


void Foam::sediBridge::check(SediStatus status, const char* what)
{
    if (status != SEDI_STATUS_OK)
    {
        fail(sedi_last_error(), status == SEDI_STATUS_INPUT_ERROR, what);
    }
}


void Foam::sediBridge::fail
(
    const std::string& message,
    const bool inputError,
    const char* what
)
{
    // In a serial run, close LAMMPS and MPI cleanly before stopping; in a
    // parallel run the error may be on some ranks only, and FatalError
    // aborts them all.
    if (!Pstream::parRun())
    {
        destroy();
    }

    // An input error names its file and entry itself; other failures say
    // which call of the bridge they came from.
    FatalErrorInFunction
        << "sedibridge: " << message.c_str();
    if (!inputError)
    {
        FatalError<< nl << "    (in sedi_bridge " << what << ")";
    }
    FatalError<< nl << exit(FatalError);
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

Foam::sediBridge::sediBridge
(
    const fvMesh& mesh,
    const dictionary& cloudDict,
    const scalar rhoFluid,
    const scalar nu
)
:
    mesh_(mesh),
    handle_(nullptr),
    rhoFluid_(rhoFluid),
    ULast_
    (
        IOobject
        (
            "ULast",
            mesh.time().timeName(),
            mesh,
            IOobject::READ_IF_PRESENT,
            IOobject::AUTO_WRITE
        ),
        mesh.lookupObject<volVectorField>("U")
    )
{
    const fileName caseDir(mesh.time().globalPath());
    check(sedi_bridge_create(caseDir.c_str(), &handle_), "create");

    // Every entry goes to the bridge, which knows the schema and rejects
    // unknown keywords; every entry it rejects is reported, at once.
    std::string rejected;
    label nRejected = 0;
    for (const entry& e : cloudDict)
    {
        const std::string value(entryText(e));
        const SediStatus status =
            sedi_bridge_set_entry(handle_, e.keyword().c_str(), value.c_str());
        if (status == SEDI_STATUS_INPUT_ERROR)
        {
            rejected += std::string(rejected.empty() ? "" : "\n") + sedi_last_error();
            ++nRejected;
        }
        else
        {
            check(status, "constant/cloudProperties");
        }
    }
    if (nRejected > 1)
    {
        fail(std::to_string(nRejected) + " entries are wrong:\n" + rejected, true, "");
    }
    else if (nRejected == 1)
    {
        fail(rejected, true, "");
    }

    check(sedi_bridge_set_fluid(handle_, rhoFluid, nu), "fluid properties");

    setMesh();

    const Time& runTime = mesh.time();
    check
    (
        sedi_bridge_start
        (
            handle_,
            runTime.deltaTValue(),
            runTime.timeName().c_str()
        ),
        "start"
    );

    const label m = substeps();
    if (m > 0)
    {
        Info<< "sedibridge: LAMMPS started, " << m
            << " DEM sub-steps per CFD step" << nl << endl;
    }
    else
    {
        Info<< "sedibridge: a prescribed bed of fixed particles, no LAMMPS"
            << nl << endl;
    }
}


// * * * * * * * * * * * * * * * * Destructor  * * * * * * * * * * * * * * * //

Foam::sediBridge::~sediBridge()
{
    destroy();
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

Foam::label Foam::sediBridge::substeps()
{
    uint64_t m = 0;
    check(sedi_bridge_substeps(handle_, &m), "substeps");
    return label(m);
}


void Foam::sediBridge::setTimeStep(const Time& runTime)
{
    const label before = substeps();
    check
    (
        sedi_bridge_set_time_step(handle_, runTime.deltaTValue()),
        "time step"
    );
    const label after = substeps();
    if (after != before)
    {
        Info<< "sedibridge: deltaT = " << runTime.deltaTValue() << " s, "
            << after << " DEM sub-steps per CFD step" << endl;
    }
}


Foam::scalar Foam::sediBridge::adjustedTimeStep
(
    const Time& runTime,
    const scalar dtWanted
)
{
    const dictionary& controls = runTime.controlDict();
    const word writeControl =
        controls.lookupOrDefault<word>("writeControl", "timeStep");
    const scalar writeInterval =
        (writeControl == "adjustableRunTime" || writeControl == "adjustable")
      ? controls.get<scalar>("writeInterval")
      : 0;
    double dt = 0;
    check
    (
        sedi_bridge_adjusted_time_step
        (
            handle_,
            dtWanted,
            runTime.value(),
            runTime.startTime().value(),
            writeInterval,
            &dt
        ),
        "adjusted time step"
    );
    return dt;
}


void Foam::sediBridge::setDriveAcceleration(const vector& a)
{
    check(sedi_bridge_set_drive_acceleration(handle_, a.cdata()), "drive");
}


void Foam::sediBridge::couple
(
    const scalar t,
    const volVectorField& U,
    const surfaceScalarField& phi,
    const volScalarField& epsf,
    const volScalarField& p,
    const volScalarField& k,
    const volScalarField& epsilon,
    volVectorField& fParticle
)
{
    // The fluid velocity at the particles: from the superficial face fluxes,
    // which hold the mixture's continuity exactly
    const volVectorField Uflux
    (
        fvc::reconstruct(fvc::interpolate(epsf)*phi)/epsf
    );
    const volTensorField gradU(fvc::grad(U));
    const volVectorField gradP(rhoFluid_*fvc::grad(p));
    const vectorField DUDt
    (
        (U.primitiveField() - ULast_.primitiveField())/mesh_.time().deltaT0Value()
      + (U.primitiveField() & gradU.primitiveField())
    );
    ULast_ = U;

    vectorField& f = fParticle.primitiveFieldRef();
    check
    (
        sedi_bridge_couple
        (
            handle_,
            t,
            int32_t(f.size()),
            reinterpret_cast<const double*>(Uflux.primitiveField().cdata()),
            reinterpret_cast<const double*>(gradU.primitiveField().cdata()),
            reinterpret_cast<const double*>(gradP.primitiveField().cdata()),
            reinterpret_cast<const double*>(DUDt.cdata()),
            k.primitiveField().cdata(),
            epsilon.primitiveField().cdata(),
            reinterpret_cast<double*>(f.data())
        ),
        "couple"
    );
    fParticle.correctBoundaryConditions();
}


void Foam::sediBridge::pressureForce(const volScalarField& p)
{
    const volVectorField gradP(rhoFluid_*fvc::grad(p));
    check
    (
        sedi_bridge_pressure_force
        (
            handle_,
            int32_t(gradP.size()),
            reinterpret_cast<const double*>(gradP.primitiveField().cdata())
        ),
        "pressure force"
    );
}


void Foam::sediBridge::cellFields
(
    const volVectorField& U,
    volScalarField& epss,
    volVectorField& Us,
    volScalarField& Kd,
    volVectorField& Ud
)
{
    const label n = U.size();
    check
    (
        sedi_bridge_cell_fields
        (
            handle_,
            int32_t(n),
            reinterpret_cast<const double*>(U.primitiveField().cdata()),
            epss.primitiveFieldRef().data(),
            reinterpret_cast<double*>(Us.primitiveFieldRef().data()),
            Kd.primitiveFieldRef().data(),
            reinterpret_cast<double*>(Ud.primitiveFieldRef().data())
        ),
        "cell fields"
    );
    epss.correctBoundaryConditions();
    Us.correctBoundaryConditions();
    Kd.correctBoundaryConditions();
    Ud.correctBoundaryConditions();
}


void Foam::sediBridge::evolve(const bool shown)
{
    check(sedi_bridge_evolve(handle_, shown), "evolve");
}


void Foam::sediBridge::write
(
    const volVectorField& U,
    const volScalarField& p
)
{
    check
    (
        sedi_bridge_write
        (
            handle_,
            U.time().value(),
            U.time().timeName().c_str(),
            U.size(),
            reinterpret_cast<const double*>(U.primitiveField().cdata()),
            p.primitiveField().cdata(),
            int32_t
            (
                U.time().controlDict().getOrDefault<label>("purgeWrite", 0)
            )
        ),
        "write"
    );
}


void Foam::sediBridge::addTime(SediTimer part, scalar seconds)
{
    check(sedi_bridge_add_time(handle_, part, seconds), "timing");
}


void Foam::sediBridge::reportTiming(const scalar t)
{
    double s[7];
    check(sedi_bridge_timing(handle_, t, s), "timing");
    const double coupling = s[2] + s[3] + s[4] + s[5] + s[6];
    const double total = max(s[0] + s[1] + coupling, VSMALL);
    auto pc = [total](double x) { return label(100*x/total + 0.5); };
    Info<< "Timing (wall s, slowest rank): cfd " << s[0] << " (" << pc(s[0])
        << "%), dem " << s[1] << " (" << pc(s[1]) << "%), coupling "
        << coupling << " (" << pc(coupling) << "%: routing " << s[2]
        << ", location " << s[3] << ", averaging " << s[4]
        << ", closures " << s[5] << ", fix exchange " << s[6] << ")"
        << nl;
    double heap[2];
    check(sedi_bridge_heap(handle_, heap), "heap");
    Info<< "Bridge heap: peak " << heap[0]/1048576 << " MB on a rank, "
        << label(heap[1] + 0.5) << " B per grain coupled there" << nl << endl;
}


// ************************************************************************* //
