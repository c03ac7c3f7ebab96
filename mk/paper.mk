# mk/paper.mk: the paper's study at the paper's scale (studies/hopping3d.study: the 3-D
# participant, 5 levels x 5 hops x 2 guesses) and its comparison with Cowburn et al. 2024
# (docs/VALIDATION.md "The paper's study at the paper's scale", docs/RUNNER.md).
#   make run-paper                  expected duration first, then hypoload run, then the comparison
#                                   with the paper and the twin experiment (PAPER_OUT)
#   make run-paper PAPER_J=1        on one worker
#   make run-paper-mpi PAPER_RANKS=4   the same through hypoload-mpi and mpirun (one worker a rank)
#   make paper-compare RUN=DIR      Tables 1-2, quadriceps, prescription and the paper's trends of
#                                   any finished run (DIR/results.json) next to the paper's values
#   make paper-twin RUN=DIR DATA=DIR   the twin experiment of a run against the truth files
# PAPER_JOB_CPU is the measured mean CPU seconds of one job of the study (docs/PERFORMANCE.md
# "The paper's study"); the estimate is jobs x PAPER_JOB_CPU / workers, the jobs already in the
# output folder's cache left out.
PAPER_STUDY   ?= studies/hopping3d.study
PAPER_DATA    ?= studies/hopping3d/data
PAPER_OUT     ?= studies/hopping3d.out
PAPER_J       ?= 2
PAPER_RANKS   ?= 2
PAPER_JOB_CPU ?= 600
MPIRUN        ?= mpirun
RUN           ?= $(PAPER_OUT)
DATA          ?= $(PAPER_DATA)

.PHONY: run-paper run-paper-mpi paper-compare paper-twin paper-estimate
# The expected duration: the study's job count (hypoload check) less the cache entries already
# in the output folder, times the measured CPU per job, over the workers.
paper-estimate: $(B)/rel/hypoload
	@if ! $(B)/rel/hypoload check --strict $(PAPER_STUDY) > /dev/null 2> $(B)/paper-check.txt; then \
	  echo "hypoload check --strict $(PAPER_STUDY) failed (are the data in $(PAPER_DATA)?):"; \
	  grep -m 5 error $(B)/paper-check.txt; exit 1; fi
	@jobs=$$($(B)/rel/hypoload check $(PAPER_STUDY) 2>/dev/null | sed -n 's/^jobs (\([0-9]*\)).*/\1/p'); \
	cached=$$(ls -d $(PAPER_OUT)/cache/[0-9a-f]* 2>/dev/null | wc -l); \
	w=$(if $(filter run-paper-mpi,$(MAKECMDGOALS)),$(PAPER_RANKS),$(PAPER_J)); \
	left=$$((jobs - cached)); [ $$left -ge 0 ] || left=0; \
	echo "hypoload: $(PAPER_STUDY): $$jobs jobs (the 3-D participant's hops x 2 guesses; fullbody3d,"; \
	echo "37 coordinates, 80 muscles, 12 spheres; the cowburn2024 protocol)."; \
	echo "$$cached already in $(PAPER_OUT)/cache, $$left to solve on $$w workers at about $(PAPER_JOB_CPU) s CPU each:"; \
	echo "expected duration about $$(( (left * $(PAPER_JOB_CPU) + w * 60 - 1) / (w * 60) )) min with $$w free cores (longer when"; \
	echo "other work shares them). Ctrl-C keeps finished jobs; the same command resumes."

run-paper: $(B)/rel/hypoload paper-estimate
	$(B)/rel/hypoload run $(PAPER_STUDY) -j $(PAPER_J) --out $(PAPER_OUT)
	@$(MAKE) --no-print-directory paper-compare RUN=$(PAPER_OUT)
	@$(MAKE) --no-print-directory paper-twin RUN=$(PAPER_OUT) DATA=$(PAPER_DATA)

run-paper-mpi: $(B)/rel/hypoload-mpi paper-estimate
	$(MPIRUN) -n $(PAPER_RANKS) $(B)/rel/hypoload-mpi run $(PAPER_STUDY) --mpi --out $(PAPER_OUT)
	@$(MAKE) --no-print-directory paper-compare RUN=$(PAPER_OUT)

paper-compare:
	python3 tools/paper_compare.py $(RUN)/results.json

paper-twin:
	python3 tools/twin_from_run.py $(RUN) $(DATA)
