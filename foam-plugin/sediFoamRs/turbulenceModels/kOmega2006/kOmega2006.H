/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::RASModels::kOmega2006

Description
    Wilcox's 2006 k-omega model, the closure of Fuhrman, Schloer and Sterner's
    RANS model of wave boundary layers and sheet flow (2013, Coastal Eng. 73,
    151) and of Larsen and Fuhrman's stable RANS of surface waves (2018, J.
    Fluid Mech. 853, 419). Debian's OpenFOAM v1912 has only the 1988 model
    (kOmega); the 2006 one differs from it in three terms (Wilcox, D. C.,
    2006, Turbulence Modeling for CFD, 3rd ed., DCW Industries, Sec. 4.3):

    - the stress limiter: the eddy viscosity uses a limited omega,
          nut = k / omegaTilde,
          omegaTilde = max(omega, Clim sqrt(2 Sbar:Sbar / betaStar)),
      Sbar = dev(symm(grad U)), Clim = 7/8: where production outruns
      dissipation (the accelerating wave, the onset of each half cycle) nut
      is bounded by the strain rate instead of k / omega;
    - the cross diffusion, + sigmaD / omega grad(k) . grad(omega) in the
      omega equation, with sigmaD = sigmaDo = 1/8 where grad(k) . grad(omega)
      > 0 and 0 elsewhere: it frees the model of the 1988 model's
      sensitivity to the free stream's omega;
    - the vortex-stretching factor of the omega equation's dissipation,
          beta = beta0 fBeta,  fBeta = (1 + 85 chi) / (1 + 100 chi),
          chi = |Omega_ij Omega_jk Shat_ki / (betaStar omega)^3|,
      Omega = skew(grad U), Shat = symm(grad U) - (1/2) div(U) I (1 in two
      dimensions, where chi is zero).

    The equations (per unit mass, the production P = nut 2 S : grad U):
        Dk/Dt = P - betaStar k omega + div((nu + alphaK k / omega) grad k)
        Domega/Dt = gamma (omega / omegaTilde) P / nut - beta omega^2
                  + sigmaD / omega grad(k) . grad(omega)
                  + div((nu + alphaOmega k / omega) grad omega)
    (gamma (omega / k) P, with P's nut = k / omegaTilde). The diffusivities
    use k / omega, not the limited nut, as Wilcox's do. The k and omega
    fields, their wall functions and the grains' damping
    (particleTurbulenceDamping) are those of Debian's k-omega models.

    The coefficients (Wilcox 2006, Table 4.3) and their dictionary names:
    \verbatim
        kOmega2006Coeffs
        {
            betaStar    0.09;     // dissipation of k (Cmu)
            beta0       0.0708;   // dissipation of omega
            gamma       0.52;     // production of omega (Wilcox's alpha, 13/25)
            Clim        0.875;    // stress limiter (7/8)
            sigmaDo     0.125;    // cross diffusion (1/8)
            alphaK      0.6;      // diffusion of k (Wilcox's sigma*)
            alphaOmega  0.5;      // diffusion of omega (Wilcox's sigma)
        }
    \endverbatim
    They give the log law's von Karman constant,
    kappa^2 = sqrt(betaStar) (beta0 / betaStar - gamma) / alphaOmega = 0.40^2.

SourceFiles
    kOmega2006.C
    makeKOmega2006.C

\*---------------------------------------------------------------------------*/

#ifndef kOmega2006_H
#define kOmega2006_H

#include "RASModel.H"
#include "eddyViscosity.H"

namespace Foam
{
namespace RASModels
{

template<class BasicTurbulenceModel>
class kOmega2006
:
    public eddyViscosity<RASModel<BasicTurbulenceModel>>
{
protected:

        dimensionedScalar betaStar_;
        dimensionedScalar beta0_;
        dimensionedScalar gamma_;
        dimensionedScalar Clim_;
        dimensionedScalar sigmaDo_;
        dimensionedScalar alphaK_;
        dimensionedScalar alphaOmega_;

        volScalarField k_;
        volScalarField omega_;

    //- The stress limiter's bound on omega, Clim sqrt(2 Sbar:Sbar / betaStar)
    //  (1/s): omegaTilde = max(omega, it)
    tmp<volScalarField> strainOmega(const volTensorField& gradU) const;

    //- The omega equation's dissipation coefficient beta0 fBeta (-)
    tmp<volScalarField::Internal> beta(const volTensorField& gradU) const;

    //- The cross-diffusion source, sigmaD / omega grad(k) . grad(omega)
    //  (1/s^2)
    tmp<volScalarField::Internal> crossDiffusion() const;

    //- nut = k / max(omega, strainOmega)
    void correctNut(const volScalarField& strainOmega);
    virtual void correctNut();

public:

    typedef typename BasicTurbulenceModel::alphaField alphaField;
    typedef typename BasicTurbulenceModel::rhoField rhoField;
    typedef typename BasicTurbulenceModel::transportModel transportModel;

    TypeName("kOmega2006");

    kOmega2006
    (
        const alphaField& alpha,
        const rhoField& rho,
        const volVectorField& U,
        const surfaceScalarField& alphaRhoPhi,
        const surfaceScalarField& phi,
        const transportModel& transport,
        const word& propertiesName = turbulenceModel::propertiesName,
        const word& type = typeName
    );

    virtual ~kOmega2006() = default;

    virtual bool read();

    //- The effective diffusivity of k, nu + alphaK k / omega (m^2/s)
    tmp<volScalarField> DkEff() const
    {
        return tmp<volScalarField>::New
        (
            "DkEff",
            alphaK_*k_/omega_ + this->nu()
        );
    }

    //- The effective diffusivity of omega, nu + alphaOmega k / omega (m^2/s)
    tmp<volScalarField> DomegaEff() const
    {
        return tmp<volScalarField>::New
        (
            "DomegaEff",
            alphaOmega_*k_/omega_ + this->nu()
        );
    }

    virtual tmp<volScalarField> k() const
    {
        return k_;
    }

    virtual tmp<volScalarField> omega() const
    {
        return omega_;
    }

    //- epsilon = betaStar k omega (m^2/s^3)
    virtual tmp<volScalarField> epsilon() const
    {
        return tmp<volScalarField>::New
        (
            IOobject
            (
                "epsilon",
                this->mesh_.time().timeName(),
                this->mesh_
            ),
            betaStar_*k_*omega_,
            omega_.boundaryField().types()
        );
    }

    virtual void correct();
};

} // End namespace RASModels
} // End namespace Foam

#ifdef NoRepository
    #include "kOmega2006.C"
#endif

#endif
