# mk/track_run.mk: the walking validation of `hypoload run` on oracle case 01 at full size
# (docs/VALIDATION.md "Tracking", docs/PERFORMANCE.md "Runner").
#   make validate-walking          one whole gait cycle, right touchdown to the next (0.618-1.852 s,
#                                  `window = "cycle"`), at N = 50, surrogates on 5000 poses, both
#                                  guesses, release binary, -j 2; then the muscle forces against
#                                  OpenSim CMC (walking_compare.py)
#   make validate-walking WALK_WINDOW=crop   the crop window with its 0.15 s margins (0.468-2.002 s)
#   make validate-walking WALK_J=1 the same on one worker (for the -j 1 / -j 2 wall times)
#   make validate-walking WALK_N=20 another mesh
# The study is tests/validation/walking_tracking.study with its test window, mesh and sample
# count replaced; the copy lives in $(B)/validate-walking/ with the oracle paths made absolute.
WALK_N ?= 50
WALK_J ?= 2
WALK_WINDOW ?= cycle
WALK_DIR := $(B)/validate-walking
WALK_STUDY := $(WALK_DIR)/walking_$(WALK_WINDOW)_N$(WALK_N).study
WALK_OUT := $(WALK_DIR)/out_$(WALK_WINDOW)_N$(WALK_N)_j$(WALK_J)
.PHONY: validate-walking
validate-walking: $(B)/rel/hypoload
	@mkdir -p $(WALK_DIR)
	@sed -e 's|\.\./\.\./\.\./shared|$(abspath ../shared)|g' -e 's|^  mesh = 10|  mesh = $(WALK_N)|' \
	  -e 's|^  window = .*|$(if $(filter cycle,$(WALK_WINDOW)),  window = "cycle",)|' -e '/^  surrogate.samples = /d' \
	  tests/validation/walking_tracking.study > $(WALK_STUDY)
	@rm -rf $(WALK_OUT)
	HYPOLOAD_STDLIB=$(abspath stdlib) /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M kB" \
	  $(B)/rel/hypoload run $(WALK_STUDY) -j $(WALK_J) --plain --out $(WALK_OUT)
	python3 tests/validation/walking_compare.py $(WALK_OUT) \
	  ../shared/oracle/01_gait10dof18musc_walk/reference/CMC/walk_subject_Actuation_force.sto
