# mk/ocp.mk: the optimal-control benchmark of ../shared/bench/OCP.md (`make bench-ocp`).
# One line per run in OCP.md's format, then a '#' line with the NLP build time and machine load.
.PHONY: bench-ocp
BENCH_OCP := $(B)/rel/bench/bench_ocp

$(BENCH_OCP): tests/bench/bench_ocp.c $(REL_OBJS) $(HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-ocp: $(BENCH_OCP)
	@for a in "-n 10 -N 50" "-n 37 -N 50" "-n 10 -N 25" "-n 10 -N 100" "-n 10 -N 200"; do \
	  $(BENCH_OCP) $$a || exit $$?; done
	@echo "# labelled runs: generated C for the per-point functions (fresh code cache, so the"
	@echo "# compile time is included), and MUMPS with the AMD ordering (mumps_pivot_order 0)"
	@rm -rf $(B)/rel/bench/cc-cache
	@$(BENCH_OCP) -n 10 -N 50 --gen --cache $(B)/rel/bench/cc-cache --label gen
	@$(BENCH_OCP) -n 37 -N 50 --gen --cache $(B)/rel/bench/cc-cache --label gen
	@$(BENCH_OCP) -n 10 -N 200 --opt mumps_pivot_order=0 --label mumps_pivot_order=0
	@$(BENCH_OCP) -n 37 -N 50 --opt mumps_pivot_order=0 --label mumps_pivot_order=0
