# mk/sx.mk: benchmarks of the numeric core (docs/PERFORMANCE.md, "Numeric core").
#   make bench-sx              the chain benchmark line of ../shared/bench/CHAIN.md, VM throughput,
#                              memory and construction scaling
#   make bench-sx-callgrind    instruction counts of the same run under callgrind (noise-free ratios)
.PHONY: bench-sx bench-sx-callgrind

$(B)/rel/bench_sx: tests/bench/bench_sx.c $(REL_OBJS) $(HEADERS) tests/unit/test_sx_chain.h tests/unit/test_sx_random.h
	@mkdir -p $(dir $@)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) -Itests/unit $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-sx: $(B)/rel/bench_sx
	$(B)/rel/bench_sx $(B)/sx-cache
