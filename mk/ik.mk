# mk/ik.mk: the inverse-kinematics benchmark (docs/PERFORMANCE.md, "Inverse kinematics").
.PHONY: bench-ik
$(B)/rel/bench_ik: tests/bench/bench_ik.c $(REL_OBJS)
	$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-ik: $(B)/rel/bench_ik
	$(B)/rel/bench_ik
