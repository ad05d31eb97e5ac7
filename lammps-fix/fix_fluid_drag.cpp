/* ----------------------------------------------------------------------
   sediFoamRs: fix fluid/drag, the fluid's force on the grains of a CFD-DEM run.
   SPDX-License-Identifier: GPL-3.0-or-later

   Syntax: fix ID group-ID fluid/drag keyword value ...

     rhof value   = carrier (fluid) density in kg/m^3: adds the added mass
                    C_vm rho_f V_p (DU_f/Dt - dv/dt), integrated implicitly (default: no added mass)
     cvm value    = added-mass coefficient C_vm, with rhof (default 0.5, a sphere)
     substep yes/no = update the drag at every DEM sub-step (default no: hold it, as SediFoam)

   Once per CFD step the bridge (sedibridge) computes the fluid force on every particle: drag, lift, buoyancy and
   the pressure-gradient force selected in the case's constant/cloudProperties. This fix fetches the records of
   its local atoms by tag at the first DEM sub-step of each CFD step and applies them at every sub-step. By default
   the force is held over the sub-steps (what the fluid's reaction was computed from, so momentum is exchanged
   exactly). With 'substep yes' the drag follows the atom within the CFD step: K (U_f(x) - v), with the fluid
   velocity carried from the coupling position by the held velocity gradient, U_f(x) = U_f(x_n) + (x - x_n).grad U_f;
   stiffer drag (small grains, M large) is then integrated stably, but the fluid's reaction stays the one computed
   at the coupling step. With 'rhof', the atom's inertia becomes m + C_vm rho_f V_p and it is pushed by
   C_vm rho_f V_p DU_f/Dt: the fix rescales the total force. Either way the fix must come after every other fix
   that adds or sets forces (fix gravity, wall/gran, freeze...), which init() checks; leave grains held by fix
   freeze out of its group (the bridge still gives their drag's reaction to the fluid). The fix's own change of the force is a
   per-atom array (N, three columns, f_ID[1..3] in dumps), and its sum over the group a global vector (N, three
   extensive components, f_ID[1..3] in thermo and fix ave/time, as fix addforce's); the held records migrate with
   the atoms. Atoms created during the run (fix pour, fix deposit) feel no fluid force until the next CFD step
   couples them.

   The style exists only in a LAMMPS instance opened by sedibridge: the bridge registers it through
   sedi_lammps_register_fix() below.
------------------------------------------------------------------------- */

#include "fix_fluid_drag.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "math_const.h"
#include "update.h"
#include "utils.h"

#include "sedibridge.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <string>
#include <utility>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using MathConst::MY_PI;

namespace {
// The force table of each LAMMPS instance that the bridge opened, and the bridge's calls (both null: opened
// without a fluid). The fix reaches the bridge only through these, so this library does not link to it.
struct Bridge {
  const SediForceTable *table;
  const SediFixApi *api;
};
std::map<LAMMPS *, Bridge> bridges;

Fix *create_fix_fluid_drag(LAMMPS *lmp, int narg, char **arg)
{
  return new FixFluidDrag(lmp, narg, arg);
}
}    // namespace

static constexpr int HELD = sizeof(SediHeldForce) / sizeof(double);

/* ---------------------------------------------------------------------- */

FixFluidDrag::FixFluidDrag(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), bridge(nullptr), api(nullptr), generation(0), rhof(0.0), cvm(0.5), substep(0), held(nullptr),
    fluid_force(nullptr), created(nullptr), created_here(0), total{0.0, 0.0, 0.0}, total_done(0)
{
  if (!atom->sphere_flag)
    error->all(FLERR, "Fix fluid/drag requires atom style sphere (the closures need each grain's diameter)");

  bool cvm_given = false;
  for (int iarg = 3; iarg < narg; iarg += 2) {
    if (iarg + 1 >= narg) error->all(FLERR, "Illegal fix fluid/drag command: keyword {} needs a value", arg[iarg]);
    if (strcmp(arg[iarg], "rhof") == 0) {
      rhof = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (rhof <= 0.0) error->all(FLERR, "Fix fluid/drag rhof must be a positive density (kg/m^3), not {}", rhof);
    } else if (strcmp(arg[iarg], "cvm") == 0) {
      cvm = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (cvm < 0.0) error->all(FLERR, "Fix fluid/drag cvm must be non-negative, not {}", cvm);
      cvm_given = true;
    } else if (strcmp(arg[iarg], "substep") == 0) {
      if (strcmp(arg[iarg + 1], "yes") == 0)
        substep = 1;
      else if (strcmp(arg[iarg + 1], "no") == 0)
        substep = 0;
      else
        error->all(FLERR, "Fix fluid/drag substep must be yes or no, not {}", arg[iarg + 1]);
    } else
      error->all(FLERR, "Illegal fix fluid/drag command: unknown keyword {} (known: rhof, cvm, substep)", arg[iarg]);
  }
  if (cvm_given && rhof == 0.0)
    error->all(FLERR, "Fix fluid/drag: cvm is the added-mass coefficient; give the carrier density with rhof too");

  auto it = bridges.find(lmp);
  if (it == bridges.end() || it->second.table == nullptr || it->second.api == nullptr)
    error->all(FLERR,
               "Fix fluid/drag has no fluid: this LAMMPS was not started by a coupled solver. "
               "Run the case with sediFoamRs, which reads the LAMMPS input script named in "
               "constant/cloudProperties (lammpsInput)");
  bridge = it->second.table;
  api = it->second.api;
  check(api->attach(bridge), "attach");
  check(api->set_options(bridge, rhof, cvm, substep), "options");

  peratom_flag = 1;
  size_peratom_cols = 3;
  peratom_freq = 1;
  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extvector = 1;
  create_attribute = 1;    // set_arrays() for the atoms that fix pour, fix deposit, ... create during a run
  maxexchange = HELD + 4;  // what pack_exchange() packs per atom

  FixFluidDrag::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < HELD; k++) held[i][k] = 0.0;
    for (int d = 0; d < 3; d++) fluid_force[i][d] = 0.0;
    created[i] = 0.0;
  }
}

/* ---------------------------------------------------------------------- */

FixFluidDrag::~FixFluidDrag()
{
  atom->delete_callback(id, Atom::GROW);
  memory->destroy(held);
  memory->destroy(fluid_force);
  memory->destroy(created);
  if (bridge) api->detach(bridge);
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
  const std::string found = problems();
  if (!found.empty()) error->all(FLERR, found);
}

/* ----------------------------------------------------------------------
   what is wrong with the fixes around this one, all of it (collective; empty if nothing): the bridge asks at
   the start, before LAMMPS runs, and init() at every run
------------------------------------------------------------------------- */

std::string FixFluidDrag::problems()
{
  std::vector<std::string> found;
  // Between CFD steps the fix swaps the fluid force in atom->f (refresh(), for 'run N pre no'), and with added
  // mass it rescales the total force: both need every other force already in atom->f, so no fix that adds or
  // sets forces may come after it. (Modify's fmask is set only at init: ask each fix.)
  bool after = false;
  for (int i = 0; i < modify->nfix; i++) {
    Fix *other = modify->fix[i];
    if (other == this) {
      after = true;
    } else if (after && (other->setmask() & POST_FORCE))
      found.push_back(fmt::format("Fix fluid/drag must be defined after every fix that adds or sets forces; fix {} "
                                  "(style {}) comes after it (leave grains held by fix freeze out of fix "
                                  "fluid/drag's group)",
                                  other->id, other->style));
  }

  // A grain that a fix moves but that is outside this fix's group would feel no fluid force (particles.dat and
  // the fluid's reaction would still count one): name the first such atom and the fix that moves it. Atoms that
  // fix freeze holds do not move (their forces are zeroed), whichever fix integrates them.
  int frozen = 0;
  for (int i = 0; i < modify->nfix; i++)
    if (strcmp(modify->fix[i]->style, "freeze") == 0) frozen |= modify->fix[i]->groupbit;
  for (int i = 0; i < modify->nfix; i++) {
    const Fix *mover = modify->fix[i];
    // fix freeze zeroes the forces of its atoms before this fix adds the fluid's: they would move
    if (strcmp(mover->style, "freeze") == 0) {
      const auto held = atoms_where([&](int m) { return (m & mover->groupbit) && (m & groupbit); });
      if (held.first > 0)
        found.push_back(fmt::format("Fix fluid/drag: fix {} (style freeze) holds {} atoms inside fix fluid/drag's group {} (atom {} "
                                    "first): the fluid force, added after freeze, would move them. Leave them out "
                                    "of fix fluid/drag's group (the bridge still gives their drag's reaction to the "
                                    "fluid)",
                                    mover->id, held.first, group->names[igroup], held.second));
    } else if (mover->time_integrate) {
      const auto moved =
          atoms_where([&](int m) { return (m & mover->groupbit) && !(m & groupbit) && !(m & frozen); });
      if (moved.first > 0)
        found.push_back(fmt::format("Fix fluid/drag: fix {} (style {}) moves {} atoms outside fix fluid/drag's group {} (atom {} "
                                    "first): they would feel no fluid force. Give fix fluid/drag the group that "
                                    "fix {} moves",
                                    mover->id, mover->style, moved.first, group->names[igroup], moved.second,
                                    mover->id));
    }
  }
  std::string all;
  for (const auto &p : found) all += (all.empty() ? "" : "\n") + p;
  return all;
}

/* ----------------------------------------------------------------------
   over all ranks, the atoms whose group mask satisfies `where`: their number and the smallest tag
------------------------------------------------------------------------- */

template <typename Where> std::pair<bigint, tagint> FixFluidDrag::atoms_where(Where where)
{
  bigint count = 0, total = 0;
  tagint first = MAXTAGINT, first_all = MAXTAGINT;
  for (int j = 0; j < atom->nlocal; j++)
    if (where(atom->mask[j])) {
      count++;
      first = std::min(first, atom->tag[j]);
    }
  MPI_Allreduce(&count, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&first, &first_all, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  return {total, first_all};
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::check(int status, const char *what)
{
  if (status != SEDI_STATUS_OK) error->one(FLERR, "Fix fluid/drag ({}): {}", what, api->last_error());
}

/* ----------------------------------------------------------------------
   take the records of this CFD step for the local atoms of the group. An
   atom created since the last coupling (by fix pour, say) has none yet: it
   feels no fluid force until the next coupling step takes it in; any other
   atom without a record is an error that names it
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
  std::vector<SediHeldForce> records(tags.size());
  std::vector<int32_t> known(tags.size());
  check(api->forces(bridge, (int32_t) tags.size(), tags.data(), records.data(), known.data()), "forces");
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < HELD; k++) held[i][k] = 0.0;
  for (size_t k = 0; k < index.size(); k++) {
    const int i = index[k];
    if (known[k]) {
      memcpy(held[i], &records[k], sizeof(SediHeldForce));
      created[i] = 0.0;
    } else if (created[i] == 0.0)
      error->one(FLERR, "Fix fluid/drag: LAMMPS owns atom {} but the bridge did not couple it in this CFD step",
                 tag[i]);
  }
}

/* ----------------------------------------------------------------------
   fetch the records of a new CFD step, if the bridge has published one;
   true if it had
------------------------------------------------------------------------- */

bool FixFluidDrag::fetch_new_forces()
{
  uint64_t current = 0;
  check(api->generation(bridge, &current), "generation");
  if (current == generation) return false;
  fetch_forces();
  generation = current;
  return true;
}

/* ----------------------------------------------------------------------
   the force on atom i after this fix, given the force before it
------------------------------------------------------------------------- */

void FixFluidDrag::apply(int i, const double *before, double *after)
{
  const SediHeldForce &h = *reinterpret_cast<const SediHeldForce *>(held[i]);
  double f[3] = {h.force[0], h.force[1], h.force[2]};
  if (substep) {
    double dx[3] = {atom->x[i][0] - h.position[0], atom->x[i][1] - h.position[1], atom->x[i][2] - h.position[2]};
    domain->minimum_image(dx[0], dx[1], dx[2]);
    const double *g = h.velocity_gradient;
    for (int j = 0; j < 3; j++) {
      const double du = dx[0] * g[j] + dx[1] * g[3 + j] + dx[2] * g[6 + j];
      f[j] += h.drag_coefficient * (du - (atom->v[i][j] - h.velocity[j]));
    }
  }
  for (int d = 0; d < 3; d++) after[d] = before[d] + f[d];
  if (rhof > 0.0) {
    // (m + m_a) dv/dt = F + m_a DU_f/Dt, integrated by the atom's integrator as m dv/dt = f
    const double r = atom->radius[i];
    const double m = atom->rmass[i];
    const double added = cvm * rhof * 4.0 / 3.0 * MY_PI * r * r * r;
    for (int d = 0; d < 3; d++) after[d] = m / (m + added) * (after[d] + added * h.fluid_acceleration[d]);
  }
}

/* ----------------------------------------------------------------------
   LAMMPS does no set-up for 'run N pre no': the first half-step of the run
   integrates the forces left in atom->f by the last step of the previous
   run, which hold the previous CFD step's fluid force. Swap it for the new
   one there, so that the new force acts over the whole CFD step.
------------------------------------------------------------------------- */

void FixFluidDrag::refresh()
{
  if (fetch_new_forces()) add_fluid_force(true);
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::post_force(int /*vflag*/)
{
  fetch_new_forces();
  add_fluid_force(false);
}

/* ----------------------------------------------------------------------
   apply the fluid force to the group's atoms, replacing the change this
   fix made last time (refresh) or on top of the forces of this step
------------------------------------------------------------------------- */

void FixFluidDrag::add_fluid_force(bool replace_previous)
{
  total_done = 0;
  double **f = atom->f;
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && created[i] == 0.0) {    // a created atom: no fluid force until coupled
      double before[3];
      for (int d = 0; d < 3; d++) before[d] = f[i][d] - (replace_previous ? fluid_force[i][d] : 0.0);
      apply(i, before, f[i]);
      for (int d = 0; d < 3; d++) fluid_force[i][d] = f[i][d] - before[d];
    }
}

/* ----------------------------------------------------------------------
   the fluid force on the group (N), component n, summed once per sub-step
------------------------------------------------------------------------- */

double FixFluidDrag::compute_vector(int n)
{
  if (!total_done) {
    double mine[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit)
        for (int d = 0; d < 3; d++) mine[d] += fluid_force[i][d];
    MPI_Allreduce(mine, total, 3, MPI_DOUBLE, MPI_SUM, world);
    total_done = 1;
  }
  return total[n];
}

/* ---------------------------------------------------------------------- */

void FixFluidDrag::grow_arrays(int nmax)
{
  memory->grow(held, nmax, HELD, "fluid/drag:held");
  memory->grow(fluid_force, nmax, 3, "fluid/drag:fluid_force");
  memory->grow(created, nmax, "fluid/drag:created");
  array_atom = fluid_force;
}

void FixFluidDrag::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < HELD; k++) held[j][k] = held[i][k];
  for (int d = 0; d < 3; d++) fluid_force[j][d] = fluid_force[i][d];
  created[j] = created[i];
}

/* ----------------------------------------------------------------------
   an atom created during the run: no fluid force until its first coupling
------------------------------------------------------------------------- */

void FixFluidDrag::set_arrays(int i)
{
  for (int k = 0; k < HELD; k++) held[i][k] = 0.0;
  for (int d = 0; d < 3; d++) fluid_force[i][d] = 0.0;
  created[i] = 1.0;
  created_here++;
}

/* ----------------------------------------------------------------------
   the atoms LAMMPS created since the last call, over all ranks (collective)
------------------------------------------------------------------------- */

bigint FixFluidDrag::take_created()
{
  bigint total = 0;
  MPI_Allreduce(&created_here, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  created_here = 0;
  return total;
}

int FixFluidDrag::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < HELD; k++) buf[k] = held[i][k];
  for (int d = 0; d < 3; d++) buf[HELD + d] = fluid_force[i][d];
  buf[HELD + 3] = created[i];
  return HELD + 4;
}

int FixFluidDrag::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < HELD; k++) held[nlocal][k] = buf[k];
  for (int d = 0; d < 3; d++) fluid_force[nlocal][d] = buf[HELD + d];
  created[nlocal] = buf[HELD + 3];
  return HELD + 4;
}

double FixFluidDrag::memory_usage()
{
  return (HELD + 4.0) * atom->nmax * sizeof(double);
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
   called by sedibridge around the 'run N' of a CFD step: on = 0 sends LAMMPS's output (the run's thermo,
   "Loop time", warnings) nowhere, as '-screen none -log none' would, and on = 1 gives it back its screen and log
   file. LAMMPS writes to screen and logfile only where they are not null, which is what those options rely on.
------------------------------------------------------------------------- */

extern "C" void sedi_lammps_output(void *handle, int on)
{
  static std::map<LAMMPS *, std::pair<FILE *, FILE *>> silenced;
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp) return;
  auto kept = silenced.find(lmp);
  if (on && kept != silenced.end()) {
    lmp->screen = kept->second.first;
    lmp->logfile = kept->second.second;
    silenced.erase(kept);
  } else if (!on && kept == silenced.end()) {
    silenced[lmp] = {lmp->screen, lmp->logfile};
    lmp->screen = nullptr;
    lmp->logfile = nullptr;
  }
}

/* ----------------------------------------------------------------------
   called by sedibridge at every coupling step (collective): the atoms LAMMPS created since the last call (fix
   pour, fix deposit, create_atoms: every atom that LAMMPS gives the fixes' set_arrays), over all ranks, as the
   first fix fluid/drag counted them; 0 without one
------------------------------------------------------------------------- */

extern "C" long long sedi_lammps_take_created(void *handle)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->modify) return 0;
  for (int i = 0; i < lmp->modify->nfix; i++)
    if (strcmp(lmp->modify->fix[i]->style, "fluid/drag") == 0)
      return static_cast<FixFluidDrag *>(lmp->modify->fix[i])->take_created();
  return 0;
}

/* ----------------------------------------------------------------------
   called by sedibridge after the input script, before LAMMPS runs (collective): what every fix fluid/drag of
   the instance finds wrong with the fixes around it (FixFluidDrag::problems), or an empty string
------------------------------------------------------------------------- */

extern "C" const char *sedi_lammps_fix_problems(void *handle)
{
  static std::string found;
  found.clear();
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->modify) return found.c_str();
  for (int i = 0; i < lmp->modify->nfix; i++)
    if (strcmp(lmp->modify->fix[i]->style, "fluid/drag") == 0) {
      const std::string mine = static_cast<FixFluidDrag *>(lmp->modify->fix[i])->problems();
      if (!mine.empty()) found += (found.empty() ? "" : "\n") + mine;
    }
  return found.c_str();
}

/* ----------------------------------------------------------------------
   called by sedibridge: the pair style's name, or null without one (LAMMPS's library interface does not say,
   and computes such as contact/atom end the process when there is none)
------------------------------------------------------------------------- */

extern "C" const char *sedi_lammps_pair_style(void *handle)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->force || !lmp->force->pair) return nullptr;
  return lmp->force->pair_style;
}

/* ----------------------------------------------------------------------
   called by sedibridge after the input script: the acceleration (m/s^2 in SI units) of the index-th fix gravity
   and its ID, and 1; 0 when there is no such fix. LAMMPS's library interface reaches no fix's extract().
------------------------------------------------------------------------- */

extern "C" int sedi_lammps_gravity(void *handle, int index, double *acceleration, const char **id)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->modify) return 0;
  int seen = 0;
  for (int i = 0; i < lmp->modify->nfix; i++) {
    Fix *fix = lmp->modify->fix[i];
    if (strcmp(fix->style, "gravity") != 0) continue;
    if (seen++ != index) continue;
    int dim = 0;
    auto gvec = static_cast<const double *>(fix->extract("gvec", dim));
    for (int d = 0; d < 3; d++) acceleration[d] = gvec ? gvec[d] : 0.0;
    *id = fix->id;
    return 1;
  }
  return 0;
}

/* ----------------------------------------------------------------------
   called by sedibridge after the input script: per direction, 1 if both ends of the box are fixed ('boundary f'),
   0 if periodic or shrink-wrapped (s, m), whose extent follows the atoms
------------------------------------------------------------------------- */

extern "C" void sedi_lammps_fixed_boundaries(void *handle, int *fixed)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  for (int d = 0; d < 3; d++)
    fixed[d] = lmp && lmp->domain && lmp->domain->boundary[d][0] == 1 && lmp->domain->boundary[d][1] == 1;
}

/* ----------------------------------------------------------------------
   called by sedibridge right after it opens LAMMPS: add the style to the instance's fix map (what the PLUGIN
   package does, which Debian's LAMMPS lacks) and remember the instance's force table (null without a fluid)
------------------------------------------------------------------------- */

extern "C" int sedi_lammps_register_fix(void *handle, const SediForceTable *table, const SediFixApi *api)
{
  auto lmp = static_cast<LAMMPS *>(handle);
  if (!lmp || !lmp->modify || !lmp->modify->fix_map) return 1;
  (*lmp->modify->fix_map)["fluid/drag"] = &create_fix_fluid_drag;
  bridges[lmp] = Bridge{table, api};
  return 0;
}
