# Build of sediFoamRs: the Rust bridge (cargo), fix fluid/drag and the solver (g++ against Debian's OpenFOAM and
# LAMMPS, with headers from their source packages, prepared by scripts/install). Outputs go to build/.
# SPDX-License-Identifier: GPL-3.0-or-later

CACHE    := .cache
FOAM_INC := $(CACHE)/openfoam-include
LMP_INC  := $(CACHE)/lammps-include
BUILD    := build
CXX      ?= g++
MPI_CFLAGS := $(shell mpicxx --showme:compile) -DOMPI_SKIP_MPICXX=1


# cargo's outputs: under CARGO_TARGET_DIR when it is set, as cargo itself does
CARGO_OUT  := $(or $(CARGO_TARGET_DIR),target)/release

BRIDGE_LIB := $(BUILD)/lib/libsedibridge.so
FIX_LIB    := $(BUILD)/lib/libsedi_lammps_fix.so
SOLVER     := $(BUILD)/bin/sediFoamRs
FOAM_LIB   := $(BUILD)/lib/libsediFoamRs.so
HEADER     := $(BUILD)/include/sedibridge.h

.PHONY: all bridge clean
MPI_COUNTS := $(BUILD)/lib/libsedi_mpi_counts.so
PINGPONG   := $(BUILD)/bin/sedi-mpi-pingpong
all: $(SOLVER) $(FOAM_LIB) $(FIX_LIB) $(BUILD)/bin/sedi-lammps $(BUILD)/bin/sedi-post $(MPI_COUNTS) $(PINGPONG)

# cargo decides itself whether anything is out of date; copy only what changed, into a new file renamed over the
# old one, so that a run using the old library or binary keeps it (copying over it in place crashes that run).
replace = cmp -s $(1) $(2) || { cp $(1) $(2).new && mv -f $(2).new $(2); }
bridge:
	cargo build --release --quiet -p sedibridge-capi -p sedibridge -p sedipost
	@mkdir -p $(BUILD)/lib $(BUILD)/bin
	@$(call replace,$(CARGO_OUT)/libsedibridge_capi.so,$(BRIDGE_LIB))
	@$(call replace,$(CARGO_OUT)/sedi-lammps,$(BUILD)/bin/sedi-lammps)
	@$(call replace,$(CARGO_OUT)/sedi-post,$(BUILD)/bin/sedi-post)

$(BRIDGE_LIB) $(HEADER) $(BUILD)/bin/sedi-lammps $(BUILD)/bin/sedi-post: bridge

# ---- fix fluid/drag: a shared library that sedibridge loads and registers into the LAMMPS it opens ----------
FIX_SRC := lammps-fix/fix_fluid_drag.cpp
# It calls the bridge only through the table of functions handed to it at registration: no link to libsedibridge.
$(FIX_LIB): $(FIX_SRC) lammps-fix/fix_fluid_drag.h $(HEADER)
	$(CXX) -std=c++11 -O2 -g -fPIC -shared -Wall -Wextra -Wno-unused-parameter \
	  $(MPI_CFLAGS) -I/usr/include/lammps -I$(LMP_INC) -I$(BUILD)/include -Ilammps-fix \
	  $(FIX_SRC) -o $@ \
	  -llammps

# ---- scripts/bench-model's tools: the MPI call counter it preloads into a run's ranks, and the ping-pong -----
$(MPI_COUNTS): tools/mpi-counts.c
	@mkdir -p $(dir $@)
	mpicc -O2 -fPIC -shared -Wall -Wextra $< -o $@.new && mv -f $@.new $@

$(PINGPONG): tools/mpi-pingpong.c
	@mkdir -p $(dir $@)
	mpicc -O2 -Wall -Wextra $< -o $@.new && mv -f $@.new $@

# ---- the solver ---------------------------------------------------------------------------------------------
FOAM_LIBS_INC := OpenFOAM OSspecific_POSIX finiteVolume meshTools sampling fvOptions \
                 TurbulenceModels_turbulenceModels TurbulenceModels_incompressible
FOAM_CXXFLAGS := -std=c++17 -m64 -pthread -fPIC -O3 -g -ftemplate-depth-100 \
  -DOPENFOAM=1912 -DWM_DP -DWM_LABEL_SIZE=32 -DNoRepository \
  -Wall -Wextra -Wno-unused-parameter -Wno-invalid-offsetof -Wno-attributes -Wno-unknown-pragmas -Wno-deprecated-declarations \
  $(addprefix -I$(FOAM_INC)/,$(FOAM_LIBS_INC)) \
  -I$(FOAM_INC)/transportModels -I$(FOAM_INC)/transportModels/incompressible/singlePhaseTransportModel \
  -I$(BUILD)/include
FOAM_LDLIBS := -Wl,--no-as-needed -lfiniteVolume -lfvOptions -lmeshTools -lsampling -lturbulenceModels \
  -lincompressibleTurbulenceModels -lincompressibleTransportModels -lOpenFOAM -lPstream -ldl -lm

SOLVER_DIR := foam-plugin/sediFoamRs
# The boundary conditions, the drives, the fvOptions and the RAS models go into libsediFoamRs.so, which the solver
# links and a case names in its controlDict (libs ("libsediFoamRs.so");) so that OpenFOAM's utilities (decomposePar,
# reconstructPar, foamToVTK, paraFoam) construct them too; the rest is the solver. A model's template body
# (turbulenceModels/<model>/<model>.C) is compiled only through its make*.C, as OpenFOAM's NoRepository builds do.
LIB_SRC    := $(wildcard $(SOLVER_DIR)/fluidDrives/*.C $(SOLVER_DIR)/boundaryConditions/*.C \
  $(SOLVER_DIR)/fvOptions/*.C $(SOLVER_DIR)/turbulenceModels/*.C)
LIB_OBJ    := $(patsubst $(SOLVER_DIR)/%.C,$(BUILD)/obj/sediFoamRs/%.o,$(LIB_SRC))
SOLVER_SRC := $(wildcard $(SOLVER_DIR)/*.C)
SOLVER_OBJ := $(patsubst $(SOLVER_DIR)/%.C,$(BUILD)/obj/sediFoamRs/%.o,$(SOLVER_SRC))

SOLVER_HEADERS := $(wildcard $(SOLVER_DIR)/*.H $(SOLVER_DIR)/*/*.H $(SOLVER_DIR)/*/*/*.[CH])
$(BUILD)/obj/sediFoamRs/%.o: $(SOLVER_DIR)/%.C $(SOLVER_HEADERS) $(HEADER) $(FOAM_INC)/.done
	@mkdir -p $(dir $@)
	$(CXX) $(FOAM_CXXFLAGS) -I$(SOLVER_DIR) -I$(SOLVER_DIR)/fluidDrives -I$(SOLVER_DIR)/boundaryConditions \
	  -I$(SOLVER_DIR)/fvOptions -I$(SOLVER_DIR)/turbulenceModels/kOmega2006 \
	  -c $< -o $@

$(FOAM_LIB): $(LIB_OBJ)
	@mkdir -p $(dir $@)
	$(CXX) -pthread -shared $(LIB_OBJ) -o $@.new $(FOAM_LDLIBS) && mv -f $@.new $@

$(SOLVER): $(SOLVER_OBJ) $(BRIDGE_LIB) $(FOAM_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -pthread $(SOLVER_OBJ) -o $@ -L$(BUILD)/lib -lsediFoamRs -lsedibridge $(FOAM_LDLIBS) \
	  -Wl,-rpath,'$$ORIGIN/../lib'

clean:
	rm -rf $(BUILD)
