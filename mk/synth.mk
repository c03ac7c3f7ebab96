# mk/synth.mk: the synthetic participant and the default study (docs/SYNTH.md).
#   make synth-data    regenerate studies/hopping_hypogravity/data/ (25 optimal control solves)
#   make synth-twin    twin experiment: track the lab files, compare with the truth
#                      (docs/VALIDATION.md "Default study"; SYNTH_TWIN_ARGS = N SAMPLES MAX_TRIALS,
#                      SYNTH_TWIN_GRF = contact | control)
#   make run-default   the default study: expected duration first, then hypoload run
#   make synth3d-data  regenerate studies/hopping3d/data/ (the 3-D participant, 25 staged solves)
.PHONY: synth-data synth-twin run-default synth3d-data
SYNTH_STUDY := studies/synthetic_participant/hopping.study
SYNTH_DATA  := studies/hopping_hypogravity/data
synth-data: $(B)/rel/hypoload
	$(B)/rel/hypoload synth $(SYNTH_STUDY) --out $(SYNTH_DATA)
	rm -rf $(SYNTH_DATA)/template

SYNTH3D_STUDY := studies/synthetic_participant/hopping3d.study
SYNTH3D_DATA  := studies/hopping3d/data
synth3d-data: $(B)/rel/hypoload
	$(B)/rel/hypoload synth $(SYNTH3D_STUDY) --out $(SYNTH3D_DATA)
	rm -rf $(SYNTH3D_DATA)/template

$(B)/rel/synth_twin: tests/validation/synth_twin.c $(REL_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
SYNTH_TWIN_ARGS ?= 50 2000 0
SYNTH_TWIN_GRF ?= contact
synth-twin: $(B)/rel/synth_twin
	$(B)/rel/synth_twin $(SYNTH_DATA) stdlib/models/hopper2d.osim $(SYNTH_TWIN_ARGS) $(B)/synth_twin.csv $(SYNTH_TWIN_GRF)

run-default: $(B)/rel/hypoload
	@echo "hypoload: the default study: 25 synthetic hops (5 gravity levels x 5) tracked with the"
	@echo "cowburn2024 protocol (mesh 50, both guesses, contact spheres, 15 muscles)."
	@echo "Expected duration on this 2-core machine: about 9 minutes with both cores free (5 min"
	@echo "19 s measured 2026-12-14, 612 s of CPU, before the mesh check; each job's 2N re-solve,"
	@echo "on by default, adds about 0.64 of that CPU; longer if other work shares the cores;"
	@echo "docs/PERFORMANCE.md 'The default study', 'Mesh check'). A guess that stalls stops at the 3000-iteration"
	@echo "cap and its trial keeps the other guess. Ctrl-C: finished jobs are kept and a rerun resumes."
	$(B)/rel/hypoload run studies/hopping_hypogravity.study -j 2
