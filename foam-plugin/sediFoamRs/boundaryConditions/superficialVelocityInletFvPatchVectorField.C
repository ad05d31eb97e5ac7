/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later
\*---------------------------------------------------------------------------*/

#include "superficialVelocityInletFvPatchVectorField.H"
#include "addToRunTimeSelectionTable.H"
#include "volFields.H"

Foam::superficialVelocityInletFvPatchVectorField::
superficialVelocityInletFvPatchVectorField
(
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF
)
:
    fixedValueFvPatchVectorField(p, iF),
    superficialVelocity_(),
    epsfName_("epsf")
{}


Foam::superficialVelocityInletFvPatchVectorField::
superficialVelocityInletFvPatchVectorField
(
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF,
    const dictionary& dict
)
:
    fixedValueFvPatchVectorField(p, iF, dict, false),
    superficialVelocity_(Function1<vector>::New("superficialVelocity", dict)),
    epsfName_(dict.getOrDefault<word>("epsf", "epsf"))
{
    if (dict.found("value"))
    {
        fvPatchVectorField::operator=(vectorField("value", dict, p.size()));
    }
    else
    {
        fvPatchVectorField::operator=
        (
            superficialVelocity_->value(db().time().timeOutputValue())
        );
    }
}


Foam::superficialVelocityInletFvPatchVectorField::
superficialVelocityInletFvPatchVectorField
(
    const superficialVelocityInletFvPatchVectorField& ptf,
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF,
    const fvPatchFieldMapper& mapper
)
:
    fixedValueFvPatchVectorField(ptf, p, iF, mapper),
    superficialVelocity_(ptf.superficialVelocity_.clone()),
    epsfName_(ptf.epsfName_)
{}


Foam::superficialVelocityInletFvPatchVectorField::
superficialVelocityInletFvPatchVectorField
(
    const superficialVelocityInletFvPatchVectorField& ptf
)
:
    fixedValueFvPatchVectorField(ptf),
    superficialVelocity_(ptf.superficialVelocity_.clone()),
    epsfName_(ptf.epsfName_)
{}


Foam::superficialVelocityInletFvPatchVectorField::
superficialVelocityInletFvPatchVectorField
(
    const superficialVelocityInletFvPatchVectorField& ptf,
    const DimensionedField<vector, volMesh>& iF
)
:
    fixedValueFvPatchVectorField(ptf, iF),
    superficialVelocity_(ptf.superficialVelocity_.clone()),
    epsfName_(ptf.epsfName_)
{}


void Foam::superficialVelocityInletFvPatchVectorField::updateCoeffs()
{
    if (updated())
    {
        return;
    }
    const vector Usup =
        superficialVelocity_->value(db().time().timeOutputValue());
    const fvPatchScalarField& epsf =
        patch().lookupPatchField<volScalarField, scalar>(epsfName_);
    operator==(Usup*(1.0/epsf));
    fixedValueFvPatchVectorField::updateCoeffs();
}


void Foam::superficialVelocityInletFvPatchVectorField::write(Ostream& os) const
{
    fvPatchVectorField::write(os);
    superficialVelocity_->writeData(os);
    os.writeEntryIfDifferent<word>("epsf", "epsf", epsfName_);
    writeEntry("value", os);
}


namespace Foam
{
    makePatchTypeField
    (
        fvPatchVectorField,
        superficialVelocityInletFvPatchVectorField
    );
}
