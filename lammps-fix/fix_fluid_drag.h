/* -*- c++ -*- ----------------------------------------------------------
   sediFoamRs: fix fluid/drag, the fluid's force on the grains of a CFD-DEM run.
   SPDX-License-Identifier: GPL-3.0-or-later
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(fluid/drag,FixFluidDrag);
// clang-format on
#else

#ifndef LMP_FIX_FLUID_DRAG_H
#define LMP_FIX_FLUID_DRAG_H

#include "fix.h"

#include <string>
#include <utility>
#include "sedibridge.h"

namespace LAMMPS_NS {

class FixFluidDrag : public Fix {
 public:
  FixFluidDrag(class LAMMPS *, int, char **);
  ~FixFluidDrag() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  double memory_usage() override;
  double compute_vector(int) override;

  // Before a run without set-up ('run N pre no'): put this CFD step's forces into the atoms' forces now, since
  // the run's first half-step uses the forces left by the last step
  void refresh();

  // What is wrong with the fixes around this one (their order, the groups they move or hold), all of it in one
  // message, or empty (collective)
  std::string problems();

  // The atoms LAMMPS created (set_arrays) since the last call, over all ranks (collective)
  bigint take_created();

 private:
  const SediForceTable *bridge;    // the coupled run's force table
  const SediFixApi *api;           // the bridge's calls on it
  unsigned long long generation;   // generation of the records held in `held`
  double rhof;                     // carrier density (kg/m^3) for the added mass; 0: no added mass
  double cvm;                      // added-mass coefficient C_vm
  int substep;                     // 1: update the drag at every sub-step from the held gradient
  double **held;                   // per-atom record of this CFD step (SediHeldForce), migrating with the atom
  double **fluid_force;            // per-atom change of the force made by this fix at the last sub-step (N)
  double *created;                 // per-atom: 1 for an atom LAMMPS created during the run (fix pour, deposit)
                                   // until the bridge first couples it, 0 otherwise; migrates with the atom
  bigint created_here;             // atoms created on this rank since the last take_created()
  double total[3];                 // the group's fluid_force summed over all ranks, once the vector is asked for
  int total_done;                  // whether total holds the sums of this sub-step

  void fetch_forces();
  bool fetch_new_forces();
  void apply(int i, const double *before, double *after);
  void add_fluid_force(bool replace_previous);
  void check(int status, const char *what);
  template <typename Where> std::pair<bigint, tagint> atoms_where(Where where);
};

}    // namespace LAMMPS_NS

#endif
#endif
