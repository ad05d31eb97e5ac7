/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::fluidDrive

Description
    What drives the flow: a uniform driving pressure gradient, given as the
    acceleration a = -grad(p_drive)/rho_f (m/s^2) that it gives the fluid.
    The fluid momentum gets eps_f a; the particles' pressure-gradient force
    gets V_p rho_f a.

    Selected in constant/driveProperties:
    \verbatim
        drive           wave;       // none | wave | meanVelocity | pressureGradient
        waveCoeffs      { u1 1.06; u2 0.22; period 5; direction (1 0 0); }
    \endverbatim

    Every entry is checked: an unknown one is an error that names it.

\*---------------------------------------------------------------------------*/

#ifndef fluidDrive_H
#define fluidDrive_H

#include "fvMesh.H"
#include "volFields.H"
#include "fvMatrices.H"
#include "IOdictionary.H"
#include "runTimeSelectionTables.H"
#include "autoPtr.H"

namespace Foam
{

class fluidDrive
{
protected:

        const fvMesh& mesh_;

        //- The <type>Coeffs sub-dictionary
        const dictionary coeffs_;

public:

    TypeName("fluidDrive");

    declareRunTimeSelectionTable
    (
        autoPtr,
        fluidDrive,
        dictionary,
        (const fvMesh& mesh, const dictionary& coeffs),
        (mesh, coeffs)
    );

    //- Construct, checking that coeffs has no entries but the allowed ones
    fluidDrive
    (
        const fvMesh& mesh,
        const dictionary& coeffs,
        std::initializer_list<const char*> allowed
    );

    //- Read constant/driveProperties and select the drive
    static autoPtr<fluidDrive> New(const fvMesh& mesh);

    //- Stop with an error naming any entry of dict not in allowed
    static void checkEntries
    (
        const dictionary& dict,
        std::initializer_list<const char*> allowed
    );

    virtual ~fluidDrive() = default;

    //- The acceleration -grad(p_drive)/rho_f at the current time (m/s^2)
    virtual vector acceleration() const = 0;

    //- Before the momentum predictor: see the assembled equation
    virtual void constrain(const fvVectorMatrix& UEqn)
    {}

    //- After each pressure correction: adjust U (mean-flow control)
    virtual void correct(volVectorField& U, const volScalarField& epsf)
    {}

    //- At the start: warn if the initial field does not fit the drive
    virtual void checkInitial
    (
        const volVectorField& U,
        const volScalarField& epsf
    ) const
    {}
};

} // End namespace Foam

#endif
