# mk/gait3d.mk: the 3-D walking validation of `hypoload run` on oracle case 03 (gait2392,
# 23 coordinates, 92 muscles; docs/VALIDATION.md "3-D walking (gait2392, 92 muscles)").
#   make validate-gait3d             one gait cycle (right touchdown 0.618 s to the next 1.852 s),
#                                    N = 50, both guesses, one worker, release binary; then the
#                                    tracking, reserves, hip_r reaction against OpenSim JointReaction
#                                    and muscle forces against OpenSim SO (gait2392_compare.py)
#   make validate-gait3d GAIT3D_N=100          another mesh (the mesh table of VALIDATION.md)
#   make validate-gait3d GAIT3D_W1=0.01        the protocol's translation weight w1 instead of w2
#   make validate-gait3d GAIT3D_GUESS=zero     one guess only
#   make validate-gait3d GAIT3D_WINDOW="0.6 s, 1.0 s" a window instead of the cycle
#   make validate-gait3d GAIT3D_SAMPLES=1000   poses of the muscle-path surrogates (default 5000)
# Each solve takes minutes of CPU (about 5 at N = 50 on a 2-core Debian 12 VM). The study is
# tests/validation/gait2392_walking.study with ORACLE replaced by the case's folder, beside the
# lab's inverse dynamics made by `hypoload id` (OpenSim's 6 Hz filter), in $(B)/validate-gait3d/.
GAIT3D_N ?= 50
GAIT3D_J ?= 1
GAIT3D_W1 ?=
GAIT3D_GUESS ?=
GAIT3D_WINDOW ?=
GAIT3D_SAMPLES ?=
GAIT3D_ORACLE := $(abspath $(or $(HYPOLOAD_ORACLE),../shared/oracle))/03_joint_reaction_gait2392
GAIT3D_TAG := N$(GAIT3D_N)$(if $(GAIT3D_W1),_w1-$(GAIT3D_W1))$(if $(GAIT3D_WINDOW),_win)$(if $(GAIT3D_SAMPLES),_s$(GAIT3D_SAMPLES))
GAIT3D_DIR := $(B)/validate-gait3d
GAIT3D_OUT := $(GAIT3D_DIR)/out_$(GAIT3D_TAG)
GAIT3D_MODEL := $(GAIT3D_ORACLE)/model/subject01_simbody_adjusted_StaticOp.osim
.PHONY: validate-gait3d
validate-gait3d: $(B)/rel/hypoload
	@[ -d $(GAIT3D_ORACLE) ] || { echo "validate-gait3d: $(GAIT3D_ORACLE) is absent (HYPOLOAD_ORACLE sets the oracle's place)"; exit 1; }
	@mkdir -p $(GAIT3D_DIR)
	$(B)/rel/hypoload id $(GAIT3D_MODEL) --coordinates $(GAIT3D_ORACLE)/input/subject01_walk1_Kinematics.sto \
	  --loads $(GAIT3D_ORACLE)/input/foot_floor_loads.xml --filter 6 -o $(GAIT3D_DIR)/subject01_walk1_id.sto
	@sed -e 's|ORACLE/|$(GAIT3D_ORACLE)/|g' -e 's|^  mesh = 50|  mesh = $(GAIT3D_N)|' \
	  $(if $(GAIT3D_W1),-e 's|^  cost.translations = paper.w2 \*|  cost.translations = $(GAIT3D_W1) *|') \
	  $(if $(GAIT3D_WINDOW),-e 's|^  window = .*|  window = [$(GAIT3D_WINDOW)]|') \
	  $(if $(GAIT3D_SAMPLES),-e 's|^  problem = walking|  problem = walking\n  surrogate.samples = $(GAIT3D_SAMPLES)|') \
	  tests/validation/gait2392_walking.study > $(GAIT3D_DIR)/gait2392_$(GAIT3D_TAG).study
	@rm -rf $(GAIT3D_OUT)
	HYPOLOAD_STDLIB=$(abspath stdlib) /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M kB" \
	  $(B)/rel/hypoload run $(GAIT3D_DIR)/gait2392_$(GAIT3D_TAG).study -j $(GAIT3D_J) --plain --quiet \
	  $(if $(GAIT3D_GUESS),--only guess=$(GAIT3D_GUESS)) --out $(GAIT3D_OUT)
	python3 tests/validation/gait2392_compare.py $(GAIT3D_OUT) $(GAIT3D_ORACLE) $(B)/rel/hypoload $(GAIT3D_MODEL) --all
