/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "fluidDrive.H"
#include "optionalDictionary.H"
#include "addToRunTimeSelectionTable.H"

namespace Foam
{
    defineTypeNameAndDebug(fluidDrive, 0);
    defineRunTimeSelectionTable(fluidDrive, dictionary);

    //- No drive: the flow is driven by its boundaries only
    class noDrive : public fluidDrive
    {
    public:
        TypeName("none");
        noDrive(const fvMesh& mesh, const dictionary& coeffs)
        :
            fluidDrive(mesh, coeffs, {})
        {}
        vector acceleration() const
        {
            return Zero;
        }
    };

    defineTypeNameAndDebug(noDrive, 0);
    addToRunTimeSelectionTable(fluidDrive, noDrive, dictionary);
}


Foam::fluidDrive::fluidDrive
(
    const fvMesh& mesh,
    const dictionary& coeffs,
    std::initializer_list<const char*> allowed
)
:
    mesh_(mesh),
    coeffs_(coeffs)
{
    checkEntries(coeffs, allowed);
}


void Foam::fluidDrive::checkEntries
(
    const dictionary& dict,
    std::initializer_list<const char*> allowed
)
{
    for (const entry& e : dict)
    {
        bool known = false;
        for (const char* name : allowed)
        {
            known = known || (e.keyword() == name);
        }
        if (!known)
        {
            OStringStream expected;
            for (const char* name : allowed)
            {
                expected<< ' ' << name;
            }
            FatalIOErrorInFunction(dict)
                << "unknown entry '" << e.keyword() << "' in "
                << dict.name() << "; expected:"
                << (allowed.size() ? expected.str().c_str() : " none")
                << exit(FatalIOError);
        }
    }
}


Foam::autoPtr<Foam::fluidDrive> Foam::fluidDrive::New(const fvMesh& mesh)
{
    IOobject io
    (
        "driveProperties",
        mesh.time().constant(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    );
    if (!optionalDictionary(io))
    {
        Info<< "No constant/driveProperties: no drive" << endl;
        return autoPtr<fluidDrive>(new noDrive(mesh, dictionary()));
    }
    IOdictionary dict(io);

    const word type(dict.get<word>("drive"));
    const word coeffsName(type + "Coeffs");
    checkEntries(dict, {"drive", coeffsName.c_str()});

    auto cstrIter = dictionaryConstructorTablePtr_->cfind(type);
    if (!cstrIter.found())
    {
        FatalIOErrorInFunction(dict)
            << "unknown drive '" << type << "'; known drives: "
            << dictionaryConstructorTablePtr_->sortedToc()
            << exit(FatalIOError);
    }

    Info<< "Selecting drive " << type << endl;
    return cstrIter()(mesh, dict.subOrEmptyDict(coeffsName));
}
