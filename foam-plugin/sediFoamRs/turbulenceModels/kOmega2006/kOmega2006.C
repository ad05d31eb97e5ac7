/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "kOmega2006.H"
#include "fvOptions.H"
#include "bound.H"

namespace Foam
{
namespace RASModels
{

template<class BasicTurbulenceModel>
tmp<volScalarField> kOmega2006<BasicTurbulenceModel>::strainOmega
(
    const volTensorField& gradU
) const
{
    return Clim_*sqrt(2/betaStar_)*mag(dev(symm(gradU)));
}


template<class BasicTurbulenceModel>
tmp<volScalarField::Internal> kOmega2006<BasicTurbulenceModel>::beta
(
    const volTensorField& gradU
) const
{
    // chi = |Omega_ij Omega_jk Shat_ki| / (betaStar omega)^3; the sign of
    // OpenFOAM's grad U (d_i U_j) flips Omega but not Omega . Omega
    const volTensorField::Internal Omega(skew(gradU()));
    const volSymmTensorField::Internal Shat
    (
        symm(gradU()) - 0.5*tr(gradU())*symmTensor::I
    );
    const volScalarField::Internal chi
    (
        mag((Omega & Omega) && Shat)/pow3(betaStar_*omega_())
    );
    return beta0_*(1 + 85*chi)/(1 + 100*chi);
}


template<class BasicTurbulenceModel>
tmp<volScalarField::Internal>
kOmega2006<BasicTurbulenceModel>::crossDiffusion() const
{
    const volScalarField::Internal gradKgradOmega
    (
        (fvc::grad(k_) & fvc::grad(omega_))()()
    );
    const dimensionedScalar zero(gradKgradOmega.dimensions(), Zero);
    return sigmaDo_*max(gradKgradOmega, zero)/omega_();
}


template<class BasicTurbulenceModel>
void kOmega2006<BasicTurbulenceModel>::correctNut
(
    const volScalarField& strainOmega
)
{
    this->nut_ = k_/max(omega_, strainOmega);
    this->nut_.correctBoundaryConditions();
    fv::options::New(this->mesh_).correct(this->nut_);

    BasicTurbulenceModel::correctNut();
}


template<class BasicTurbulenceModel>
void kOmega2006<BasicTurbulenceModel>::correctNut()
{
    correctNut(strainOmega(fvc::grad(this->U_)));
}


template<class BasicTurbulenceModel>
kOmega2006<BasicTurbulenceModel>::kOmega2006
(
    const alphaField& alpha,
    const rhoField& rho,
    const volVectorField& U,
    const surfaceScalarField& alphaRhoPhi,
    const surfaceScalarField& phi,
    const transportModel& transport,
    const word& propertiesName,
    const word& type
)
:
    eddyViscosity<RASModel<BasicTurbulenceModel>>
    (
        type,
        alpha,
        rho,
        U,
        alphaRhoPhi,
        phi,
        transport,
        propertiesName
    ),
    betaStar_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "betaStar",
            this->coeffDict_,
            0.09
        )
    ),
    beta0_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "beta0",
            this->coeffDict_,
            0.0708
        )
    ),
    gamma_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "gamma",
            this->coeffDict_,
            0.52
        )
    ),
    Clim_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "Clim",
            this->coeffDict_,
            0.875
        )
    ),
    sigmaDo_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "sigmaDo",
            this->coeffDict_,
            0.125
        )
    ),
    alphaK_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "alphaK",
            this->coeffDict_,
            0.6
        )
    ),
    alphaOmega_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "alphaOmega",
            this->coeffDict_,
            0.5
        )
    ),
    k_
    (
        IOobject
        (
            IOobject::groupName("k", alphaRhoPhi.group()),
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::MUST_READ,
            IOobject::AUTO_WRITE
        ),
        this->mesh_
    ),
    omega_
    (
        IOobject
        (
            IOobject::groupName("omega", alphaRhoPhi.group()),
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::MUST_READ,
            IOobject::AUTO_WRITE
        ),
        this->mesh_
    )
{
    bound(k_, this->kMin_);
    bound(omega_, this->omegaMin_);

    if (type == typeName)
    {
        this->printCoeffs(type);
    }
}


template<class BasicTurbulenceModel>
bool kOmega2006<BasicTurbulenceModel>::read()
{
    if (eddyViscosity<RASModel<BasicTurbulenceModel>>::read())
    {
        betaStar_.readIfPresent(this->coeffDict());
        beta0_.readIfPresent(this->coeffDict());
        gamma_.readIfPresent(this->coeffDict());
        Clim_.readIfPresent(this->coeffDict());
        sigmaDo_.readIfPresent(this->coeffDict());
        alphaK_.readIfPresent(this->coeffDict());
        alphaOmega_.readIfPresent(this->coeffDict());
        return true;
    }
    return false;
}


template<class BasicTurbulenceModel>
void kOmega2006<BasicTurbulenceModel>::correct()
{
    if (!this->turbulence_)
    {
        return;
    }

    const alphaField& alpha = this->alpha_;
    const rhoField& rho = this->rho_;
    const surfaceScalarField& alphaRhoPhi = this->alphaRhoPhi_;
    const volVectorField& U = this->U_;
    fv::options& fvOptions(fv::options::New(this->mesh_));

    eddyViscosity<RASModel<BasicTurbulenceModel>>::correct();

    const volScalarField::Internal divU
    (
        fvc::div(fvc::absolute(this->phi(), U))().v()
    );

    const tmp<volTensorField> tgradU = fvc::grad(U);
    const volScalarField::Internal GbyNu
    (
        tgradU().v() && dev(twoSymm(tgradU().v()))
    );
    // The production of k with the limited nut of the last correction
    const volScalarField::Internal G(this->GName(), this->nut_()*GbyNu);
    // the limiter's bound on omega, of this step's U: for omega's production
    // here and for nut after the solves
    const volScalarField limit(strainOmega(tgradU()));
    // gamma (omega / k) P = gamma (omega / omegaTilde) G / nut
    const volScalarField::Internal omegaByOmegaTilde
    (
        omega_()/max(omega_, limit)()()
    );
    const volScalarField::Internal beta(this->beta(tgradU()));

    // The wall functions set omega, and G, in the wall cells
    omega_.boundaryFieldRef().updateCoeffs();

    tmp<fvScalarMatrix> omegaEqn
    (
        fvm::ddt(alpha, rho, omega_)
      + fvm::div(alphaRhoPhi, omega_)
      - fvm::laplacian(alpha*rho*DomegaEff(), omega_)
     ==
        gamma_*alpha()*rho()*omegaByOmegaTilde*GbyNu
      - fvm::SuSp(((2.0/3.0)*gamma_)*alpha()*rho()*divU, omega_)
      - fvm::Sp(beta*alpha()*rho()*omega_(), omega_)
      + alpha()*rho()*crossDiffusion()
      + fvOptions(alpha, rho, omega_)
    );

    omegaEqn.ref().relax();
    fvOptions.constrain(omegaEqn.ref());
    omegaEqn.ref().boundaryManipulate(omega_.boundaryFieldRef());
    solve(omegaEqn);
    fvOptions.correct(omega_);
    bound(omega_, this->omegaMin_);

    tmp<fvScalarMatrix> kEqn
    (
        fvm::ddt(alpha, rho, k_)
      + fvm::div(alphaRhoPhi, k_)
      - fvm::laplacian(alpha*rho*DkEff(), k_)
     ==
        alpha()*rho()*G
      - fvm::SuSp((2.0/3.0)*alpha()*rho()*divU, k_)
      - fvm::Sp(betaStar_*alpha()*rho()*omega_(), k_)
      + fvOptions(alpha, rho, k_)
    );

    kEqn.ref().relax();
    fvOptions.constrain(kEqn.ref());
    solve(kEqn);
    fvOptions.correct(k_);
    bound(k_, this->kMin_);

    correctNut(limit);
}

} // End namespace RASModels
} // End namespace Foam
