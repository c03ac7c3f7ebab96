# mk/data.mk: data-pipeline benchmark (see docs/PERFORMANCE.md, "Data pipeline").
#
#   make bench-data   generate a ~50 MB OpenSim .mot (118,000 rows x 25 columns, written like
#                     OpenSim's %16.8f tab-separated Storage files) under $(B)/bench/, then time
#                     `hypoload table FILE --summary` on it (best of 3). The file is generated at
#                     bench time and never committed. Then one timed run of each named
#                     pipeline over all 24 columns (`hypoload table FILE --pipeline NAME`).

DATA_BENCH_DIR := $(B)/bench/data
DATA_BENCH_MOT = $(DATA_BENCH_DIR)/big_$(DATA_BENCH_ROWS).mot
DATA_BENCH_ROWS ?= 118000

.PHONY: bench-data
bench-data: $(B)/rel/hypoload
	@mkdir -p $(DATA_BENCH_DIR)
	@if [ ! -s $(DATA_BENCH_MOT) ]; then \
	  echo "generating $(DATA_BENCH_MOT) ($(DATA_BENCH_ROWS) rows)"; \
	  awk -v n=$(DATA_BENCH_ROWS) 'BEGIN { \
	    printf "Coordinates\nversion=1\nnRows=%d\nnColumns=25\ninDegrees=yes\nendheader\ntime", n; \
	    for (c = 1; c <= 24; c++) printf "\tq%d", c; printf "\n"; \
	    for (i = 0; i < n; i++) { t = i / 1000.0; printf "%16.8f", t; \
	      for (c = 1; c <= 24; c++) printf "\t%16.8f", 40 * sin(0.7 * c * t + c); printf "\n"; } }' \
	    > $(DATA_BENCH_MOT); \
	fi
	@ls -l $(DATA_BENCH_MOT) | awk '{ printf "file: %.1f MB\n", $$5 / 1e6 }'
	@best=999; for k in 1 2 3; do \
	  s=$$(date +%s.%N); $(B)/rel/hypoload table $(DATA_BENCH_MOT) --summary > /dev/null || exit 1; e=$$(date +%s.%N); \
	  d=$$(echo "$$e - $$s" | bc -l); echo "run $$k: $$d s"; \
	  best=$$(echo "if ($$d < $$best) $$d else $$best" | bc -l); done; \
	echo "bench-data: read $(DATA_BENCH_ROWS) rows in $$best s (best of 3)"
	@for p in cowburn2024 opensim; do \
	  s=$$(date +%s.%N); $(B)/rel/hypoload table $(DATA_BENCH_MOT) --pipeline $$p > /dev/null || exit 1; e=$$(date +%s.%N); \
	  echo "bench-data: read + pipeline $$p on 24 columns: $$(echo "$$e - $$s" | bc -l) s"; done
