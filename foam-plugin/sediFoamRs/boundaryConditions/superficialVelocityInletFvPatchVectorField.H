/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Class
    Foam::superficialVelocityInletFvPatchVectorField

Description
    Inlet of a column (fluidised bed, packed column): a fixed superficial
    velocity eps_f U, a value or a table in time, so that the fluid velocity
    on the patch is U = superficialVelocity/eps_f. Use a fixed pressure at
    the outlet.

    \verbatim
    inlet
    {
        type                superficialVelocityInlet;
        superficialVelocity constant (0 0.01 0);  // m/s; or table ((0 (0 0 0)) (1 (0 0.01 0)))
        epsf                epsf;                 // optional: the fluid-fraction field
        value               uniform (0 0 0);
    }
    \endverbatim

\*---------------------------------------------------------------------------*/

#ifndef superficialVelocityInletFvPatchVectorField_H
#define superficialVelocityInletFvPatchVectorField_H

#include "fixedValueFvPatchFields.H"
#include "Function1.H"

namespace Foam
{

class superficialVelocityInletFvPatchVectorField
:
    public fixedValueFvPatchVectorField
{
    autoPtr<Function1<vector>> superficialVelocity_;
    word epsfName_;

public:

    TypeName("superficialVelocityInlet");

    superficialVelocityInletFvPatchVectorField
    (
        const fvPatch&,
        const DimensionedField<vector, volMesh>&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const fvPatch&,
        const DimensionedField<vector, volMesh>&,
        const dictionary&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const superficialVelocityInletFvPatchVectorField&,
        const fvPatch&,
        const DimensionedField<vector, volMesh>&,
        const fvPatchFieldMapper&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const superficialVelocityInletFvPatchVectorField&
    );

    superficialVelocityInletFvPatchVectorField
    (
        const superficialVelocityInletFvPatchVectorField&,
        const DimensionedField<vector, volMesh>&
    );

    virtual tmp<fvPatchVectorField> clone() const
    {
        return tmp<fvPatchVectorField>
        (
            new superficialVelocityInletFvPatchVectorField(*this)
        );
    }

    virtual tmp<fvPatchVectorField> clone
    (
        const DimensionedField<vector, volMesh>& iF
    ) const
    {
        return tmp<fvPatchVectorField>
        (
            new superficialVelocityInletFvPatchVectorField(*this, iF)
        );
    }

    virtual void updateCoeffs();

    virtual void write(Ostream&) const;
};

} // End namespace Foam

#endif
