# mk/muscle.mk: LAPACK for the polynomial-surrogate least squares (path_poly.c, dgels), and the
# muscle/path/contact benchmark (make bench-muscle; figures in docs/PERFORMANCE.md).
LDLIBS += -llapack -lblas

.PHONY: bench-muscle
bench-muscle: $(B)/rel/bench_muscle
	$(B)/rel/bench_muscle

$(B)/rel/bench_muscle: tests/bench/bench_muscle.c $(REL_OBJS)
	@mkdir -p $(dir $@)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
