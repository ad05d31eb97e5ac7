/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::fv::particleTurbulenceDamping

Description
    The grains' damping of a k-omega model's turbulence, the drag terms of
    SedFoam-2.0's two-phase k-omega (Chauchat et al. 2017, Geosci. Model Dev.
    10, 4367; after Amoudry 2014; its stratification term is left out): the
    drag's work on the fluid's fluctuations, 2 (1 - t_mf) beta k per unit
    volume (beta = rho_f Kd, the drag per unit volume and slip), takes k, per
    unit mass of fluid, at the rate
        r = 2 (1 - t_mf) Kd / eps_f,
        S_k = -r k,   S_omega = -C3omega r omega,
    with Kd the solver's drag coefficient per unit volume and fluid density
    (1/s; the fluid's momentum per unit volume, eps_f U, gets -Kd (U - Ud)),
    and t_mf = exp(-B St) the grains' share of the fluid's fluctuations,
    St = t_p / t_l the grains' drag relaxation time
        t_p = rho_s eps_s / (rho_f Kd)
    over the eddies' time k / (6 epsilon) = 1 / (6 betaStar omega). The net
    damping of nut = k / omega is r (1 - C3omega). Without it a k-omega
    model's turbulence passes unhindered into a packed bed (nothing takes k
    there but the model's own dissipation) and mixes momentum deep into the
    sheet.

    Both sinks are implicit (fvm::Sp, rates >= 0), so they keep k and omega
    positive at any step. The option acts on every cell (where there are no
    grains Kd is zero), on the fields named k and omega of the incompressible
    k-omega models (kOmega, kOmegaSST, kOmega2006): the turbulence model's own.

    \verbatim
    particleDamping
    {
        type            particleTurbulenceDamping;
        particleTurbulenceDampingCoeffs
        {
            fields          (k omega);  // k first, then omega
            particleDensity 2650;       // kg/m^3, rho_s (the fluid's: rhob of
                                        // transportProperties)
            C3omega         0.35;       // default 0.35 (SedFoam-2.0's)
            B               0.25;       // default 0.25 (SedFoam-2.0's)
            betaStar        0.09;       // default 0.09 (the k-omega models')
        }
    }
    \endverbatim

\*---------------------------------------------------------------------------*/

#ifndef fv_particleTurbulenceDamping_H
#define fv_particleTurbulenceDamping_H

#include "fvOption.H"

namespace Foam
{
namespace fv
{

class particleTurbulenceDamping : public option
{
    scalar particleDensity_;
    scalar C3omega_;
    scalar B_;
    scalar betaStar_;

    //- The damping rate of k, 2 (1 - t_mf) Kd / eps_f (1/s), with omega as
    //  it is: the model solves omega before k, so each equation takes the
    //  rate of its own moment
    tmp<volScalarField> kRate() const;

    //- A field of the mesh's database, else an error naming this option's
    //  dictionary and what it needs the field for
    const volScalarField& lookupField(const word& name, const char* why) const;

public:

    TypeName("particleTurbulenceDamping");

    particleTurbulenceDamping
    (
        const word& name,
        const word& modelType,
        const dictionary& dict,
        const fvMesh& mesh
    );

    virtual void addSup(fvMatrix<scalar>& eqn, const label fieldi);

    virtual void addSup
    (
        const volScalarField& rho,
        fvMatrix<scalar>& eqn,
        const label fieldi
    );

    virtual bool read(const dictionary& dict);
};

} // End namespace fv
} // End namespace Foam

#endif
