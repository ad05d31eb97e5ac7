/* ----------------------------------------------------------------------
   sediFoamRs: fix fluid/drag, the fluid's force on the grains of a CFD-DEM run.
   SPDX-License-Identifier: GPL-3.0-or-later

   Syntax: fix ID group-ID fluid/drag

   Once per CFD step the bridge (sedibridge) computes the fluid force on every particle: drag, buoyancy and the
   other closures selected in the case's constant/cloudProperties. This fix fetches the forces of its local atoms
   by tag at the first DEM sub-step of each CFD step and adds them to the atoms' forces at every sub-step. The
   held forces are a per-atom array (N, three columns, f_ID[1..3] in dumps) that migrates with the atoms.

   The style exists only in a LAMMPS instance opened by sedibridge: the bridge registers it through
   sedi_lammps_register_fix() below.
------------------------------------------------------------------------- */

#include "fix_fluid_drag.h"

#include "atom.h"
#include "error.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "update.h"

#include "sedibridge.h"

#include <cstring>
#include <map>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
// The force table of each LAMMPS instance that the bridge opened (null: opened without a fluid).
std::map<LAMMPS *, const SediForceTable *> bridges;

Fix *create_fix_fluid_drag(LAMMPS *lmp, int narg, char **arg)
{
  return new FixFluidDrag(lmp, narg, arg);
}
}    // namespace

/* ---------------------------------------------------------------------- */

FixFluidDrag::FixFluidDrag(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), bridge(nullptr), generation(0), fluid_force(nullptr)
{
  if (narg != 3) error->all(FLERR, "Illegal fix fluid/drag command: expected 'fix ID group-ID fluid/drag'");
  if (!atom->sphere_flag)
    error->all(FLERR, "Fix fluid/drag requires atom style sphere (the closures need each grain's diameter)");

  auto it = bridges.find(lmp);
  if (it == bridges.end() || it->second == nullptr)
    error->all(FLERR,
               "Fix fluid/drag has no fluid: this LAMMPS was not started by a coupled solver. "
               "Run the case with sediFoamRs, which reads the LAMMPS input script named in "
               "constant/cloudProperties (lammpsInput)");
  bridge = it->second;
  check(sedi_fix_attach(bridge), "attach");

  peratom_flag = 1;
  size_peratom_cols = 3;
  peratom_freq = 1;

  FixFluidDrag::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  for (int i = 0; i < atom->nlocal; i++) fluid_force[i][0] = fluid_force[i][1] = fluid_force[i][2] = 0.0;
}

/* ---------------------------------------------------------------------- */

FixFluidDrag::~FixFluidDrag()
{
  atom->delete_callback(id, Atom::GROW);
  memory->destroy(fluid_force);
  if (bridge) sedi_fix_detach(bridge);
}

/* ---------------------------------------------------------------------- */

int FixFluidDrag::setmask()
{
  return POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::init()
{
  if (update->whichflag == 2)
    error->all(FLERR, "Fix fluid/drag cannot be used with minimization: the fluid forces belong to a dynamic run");
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::check(int status, const char *what)
{
  if (status != SEDI_STATUS_OK) error->one(FLERR, "Fix fluid/drag ({}): {}", what, sedi_last_error());
}

/* ----------------------------------------------------------------------
   take the forces of this CFD step for the local atoms of the group
------------------------------------------------------------------------- */

void FixFluidDrag::fetch_forces()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;

  std::vector<int> index;
  std::vector<int32_t> tags;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) {
      index.push_back(i);
      tags.push_back(tag[i]);
    }
  std::vector<double> forces(3 * tags.size());
  check(sedi_fix_forces(bridge, (int32_t) tags.size(), tags.data(), forces.data()), "forces");
  for (int i = 0; i < nlocal; i++) fluid_force[i][0] = fluid_force[i][1] = fluid_force[i][2] = 0.0;
  for (size_t k = 0; k < index.size(); k++)
    for (int d = 0; d < 3; d++) fluid_force[index[k]][d] = forces[3 * k + d];
}

/* ----------------------------------------------------------------------
   LAMMPS does no set-up for 'run N pre no': the first half-step of the run
   integrates the forces left in atom->f by the last step of the previous
   run, which hold the previous CFD step's fluid force. Swap it for the new
   one there, so that the new force acts over the whole CFD step.
------------------------------------------------------------------------- */

void FixFluidDrag::refresh()
{
  uint64_t current = 0;
  check(sedi_fix_generation(bridge, &current), "generation");
  if (current == generation) return;

  const int nlocal = atom->nlocal;
  std::vector<double> previous(3 * nlocal);
  for (int i = 0; i < nlocal; i++)
    for (int d = 0; d < 3; d++) previous[3 * i + d] = fluid_force[i][d];
  fetch_forces();
  generation = current;

  double **f = atom->f;
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit)
      for (int d = 0; d < 3; d++) f[i][d] += fluid_force[i][d] - previous[3 * i + d];
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::post_force(int /*vflag*/)
{
  uint64_t current = 0;
  check(sedi_fix_generation(bridge, &current), "generation");
  if (current != generation) {
    fetch_forces();
    generation = current;
  }

  double **f = atom->f;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) {
      f[i][0] += fluid_force[i][0];
      f[i][1] += fluid_force[i][1];
      f[i][2] += fluid_force[i][2];
    }
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::grow_arrays(int nmax)
{
  memory->grow(fluid_force, nmax, 3, "fluid/drag:fluid_force");
  array_atom = fluid_force;
}

void FixFluidDrag::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int d = 0; d < 3; d++) fluid_force[j][d] = fluid_force[i][d];
}

int FixFluidDrag::pack_exchange(int i, double *buf)
{
  for (int d = 0; d < 3; d++) buf[d] = fluid_force[i][d];
  return 3;
}

int FixFluidDrag::unpack_exchange(int nlocal, double *buf)
{
  for (int d = 0; d < 3; d++) fluid_force[nlocal][d] = buf[d];
  return 3;
}

double FixFluidDrag::memory_usage()
{
  return 3.0 * atom->nmax * sizeof(double);
}

/* ----------------------------------------------------------------------
   called by sedibridge before each 'run N pre no': refresh every fix
   fluid/drag of the instance
------------------------------------------------------------------------- */

extern "C" int sedi_lammps_refresh_forces(void *handle)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->modify) return 1;
  for (int i = 0; i < lmp->modify->nfix; i++)
    if (strcmp(lmp->modify->fix[i]->style, "fluid/drag") == 0)
      static_cast<FixFluidDrag *>(lmp->modify->fix[i])->refresh();
  return 0;
}

/* ----------------------------------------------------------------------
   called by sedibridge right after it opens LAMMPS: add the style to the instance's fix map (what the PLUGIN
   package does, which Debian's LAMMPS lacks) and remember the instance's force table (null without a fluid)
------------------------------------------------------------------------- */

extern "C" int sedi_lammps_register_fix(void *handle, const SediForceTable *table)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->modify || !lmp->modify->fix_map) return 1;
  (*lmp->modify->fix_map)["fluid/drag"] = &create_fix_fluid_drag;
  bridges[lmp] = table;
  return 0;
}
