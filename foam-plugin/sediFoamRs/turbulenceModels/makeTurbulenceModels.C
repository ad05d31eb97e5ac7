/*---------------------------------------------------------------------------*\
  sediFoamRs: CFD-DEM sediment transport on Debian's OpenFOAM v1912 and LAMMPS.
  SPDX-License-Identifier: GPL-3.0-or-later

Description
    Adds sediFoamRs' RAS models to the run-time selection table of the
    incompressible turbulence models of Debian's OpenFOAM
    (libincompressibleTurbulenceModels.so defines the table and its base
    types; here they are only named): a case selects them in
    constant/turbulenceProperties, RAS { RASModel kOmega2006; }, with
    libs ("libsediFoamRs.so"); in its controlDict.
\*---------------------------------------------------------------------------*/

#include "IncompressibleTurbulenceModel.H"
#include "incompressible/transportModel/transportModel.H"
#include "addToRunTimeSelectionTable.H"
#include "makeTurbulenceModel.H"
#include "RASModel.H"
#include "kOmega2006.H"

namespace Foam
{
    typedef IncompressibleTurbulenceModel<transportModel>
        transportModelIncompressibleTurbulenceModel;
    typedef RASModel<transportModelIncompressibleTurbulenceModel>
        RAStransportModelIncompressibleTurbulenceModel;
}

makeTemplatedTurbulenceModel
(
    transportModelIncompressibleTurbulenceModel,
    RAS,
    kOmega2006
);
