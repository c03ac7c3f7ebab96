# mk/model.mk: benchmarks of the .osim reader and the multibody graphs (docs/PERFORMANCE.md).
.PHONY: bench-model
$(B)/rel/bench_model: tests/bench/bench_model.c $(REL_OBJS)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-model: $(B)/rel/bench_model
	$(B)/rel/bench_model
