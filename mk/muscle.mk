# mk/muscle.mk: the muscle/path/contact benchmark (make bench-muscle; figures in
# docs/PERFORMANCE.md). LAPACK (path_poly.c) is linked from the Makefile's one list.

.PHONY: bench-muscle
bench-muscle: $(B)/rel/bench_muscle
	$(B)/rel/bench_muscle

$(B)/rel/bench_muscle: tests/bench/bench_muscle.c $(REL_OBJS)
	@mkdir -p $(dir $@)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
