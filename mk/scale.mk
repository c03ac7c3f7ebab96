# mk/scale.mk: the scaling benchmark (docs/PERFORMANCE.md, "Scaling").
.PHONY: bench-scale
$(B)/rel/bench_scale: tests/bench/bench_scale.c $(REL_OBJS)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-scale: $(B)/rel/bench_scale
	$(B)/rel/bench_scale
