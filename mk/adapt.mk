# mk/adapt.mk: benchmark of the adaptation module (docs/PERFORMANCE.md, docs/VALIDATION.md).
.PHONY: bench-adapt
$(B)/rel/bench_adapt: tests/bench/bench_adapt.c $(REL_OBJS)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-adapt: $(B)/rel/bench_adapt
	$(B)/rel/bench_adapt
