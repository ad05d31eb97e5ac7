/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "particleTurbulenceDamping.H"
#include "fvMatrices.H"
#include "fvmSup.H"
#include "physicalEntry.H"
#include "addToRunTimeSelectionTable.H"

namespace Foam
{
namespace fv
{
    defineTypeNameAndDebug(particleTurbulenceDamping, 0);
    addToRunTimeSelectionTable(option, particleTurbulenceDamping, dictionary);
}
}


Foam::fv::particleTurbulenceDamping::particleTurbulenceDamping
(
    const word& name,
    const word& modelType,
    const dictionary& dict,
    const fvMesh& mesh
)
:
    option(name, modelType, dict, mesh),
    particleDensity_(0),
    C3omega_(0),
    B_(0),
    betaStar_(0)
{
    read(dict);
}


bool Foam::fv::particleTurbulenceDamping::read(const dictionary& dict)
{
    if (!option::read(dict))
    {
        return false;
    }
    fieldNames_ = coeffs_.getOrDefault<wordList>("fields", wordList{"k", "omega"});
    if (fieldNames_.size() != 2)
    {
        FatalIOErrorInFunction(coeffs_)
            << coeffs_.name().c_str() << ": entry 'fields' has "
            << fieldNames_.size() << " names; expected the turbulence "
            << "model's k and omega, e.g. fields (k omega);"
            << exit(FatalIOError);
    }
    applied_.setSize(fieldNames_.size(), false);
    // k first, then omega: the rates differ (C3omega), so the order is checked by the fields' dimensions
    // (the solver makes the turbulence model, and its fields, before the fvOptions)
    const dimensionSet dims[2] = {sqr(dimVelocity), inv(dimTime)};
    for (label i = 0; i < 2; i++)
    {
        const volScalarField* f = mesh_.findObject<volScalarField>(fieldNames_[i]);
        if (f && f->dimensions() != dims[i])
        {
            FatalIOErrorInFunction(coeffs_)
                << coeffs_.name().c_str() << ": entry 'fields': " << fieldNames_[i]
                << " has dimensions " << f->dimensions() << "; expected k (m^2/s^2) then omega (1/s), "
                << "e.g. fields (k omega);" << exit(FatalIOError);
        }
    }
    particleDensity_ = physicalEntry
    (
        coeffs_, "particleDensity", dimDensity,
        "the grains' density in kg/m^3, e.g. particleDensity 2650;"
    ).value();
    C3omega_ = physicalEntryOrDefault
    (
        coeffs_, "C3omega", dimless, 0.35,
        "the share of k's damping rate that omega takes, e.g. C3omega 0.35;",
        physicalBound::nonNegative
    ).value();
    B_ = physicalEntryOrDefault
    (
        coeffs_, "B", dimless, 0.25,
        "t_mf = exp(-B St)'s coefficient, e.g. B 0.25;",
        physicalBound::nonNegative
    ).value();
    betaStar_ = physicalEntryOrDefault
    (
        coeffs_, "betaStar", dimless, 0.09,
        "the k-omega model's beta*, epsilon = betaStar k omega, e.g. "
        "betaStar 0.09;"
    ).value();
    return true;
}


const Foam::volScalarField& Foam::fv::particleTurbulenceDamping::lookupField
(
    const word& name,
    const char* why
) const
{
    const volScalarField* field = mesh_.findObject<volScalarField>(name);
    if (!field)
    {
        FatalIOErrorInFunction(coeffs_)
            << coeffs_.name().c_str() << ": no field '" << name << "' ("
            << why << "): particleTurbulenceDamping is for sediFoamRs with a "
            << "k-omega model (kOmega, kOmegaSST, kOmega2006)" << exit(FatalIOError);
    }
    return *field;
}


Foam::tmp<Foam::volScalarField>
Foam::fv::particleTurbulenceDamping::kRate() const
{
    const volScalarField& Kd = lookupField("Kd", "the grains' drag coefficient");
    const volScalarField& epss = lookupField("epss", "the solid fraction");
    const volScalarField& epsf = lookupField("epsf", "the fluid fraction");
    const volScalarField& omega = lookupField(fieldNames_[1], "the second of 'fields'");
    const IOdictionary& transport =
        mesh_.lookupObject<IOdictionary>("transportProperties");
    const scalar rhof = dimensionedScalar("rhob", dimDensity, transport).value();

    // St = t_p / t_l = (rho_s eps_s / (rho_f Kd)) 6 betaStar omega; where
    // Kd = 0 (no grains) the rate 2 (1 - t_mf) Kd / eps_f is zero whatever t_mf
    const dimensionedScalar KdSmall("KdSmall", Kd.dimensions(), VSMALL);
    const volScalarField St
    (
        6*betaStar_*omega*(particleDensity_/rhof)*epss/(Kd + KdSmall)
    );
    return 2*(1 - exp(-B_*St))*Kd/max(epsf, dimensionedScalar("epsfSmall", dimless, SMALL));
}


void Foam::fv::particleTurbulenceDamping::addSup
(
    fvMatrix<scalar>& eqn,
    const label fieldi
)
{
    const tmp<volScalarField> rate(kRate());
    if (fieldi == 0)
    {
        eqn -= fvm::Sp(rate(), eqn.psi());
    }
    else
    {
        eqn -= fvm::Sp(C3omega_*rate(), eqn.psi());
    }
}


void Foam::fv::particleTurbulenceDamping::addSup
(
    const volScalarField& rho,
    fvMatrix<scalar>& eqn,
    const label fieldi
)
{
    FatalErrorInFunction
        << name() << ": particleTurbulenceDamping is for the incompressible "
        << "turbulence models of sediFoamRs" << exit(FatalError);
}
