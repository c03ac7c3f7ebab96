# mk/track3d.mk: tracking at 3-D scale (docs/PERFORMANCE.md "Tracking at 3-D scale").
#   make bench-track3d                   6, 10, 23 and 37 coordinates: hopper2d bounce (N = 50),
#       case 01 gait cycle (N = 50), case 03 stance 0.6-1.0 s (N = 20, the lab's ID tracked),
#       the fullbody3d hop (hop3d: 37 coordinates, 80 muscles, 12 spheres, N = 50)
#   make bench-track3d TRACK3D_LONG=1    adds the case 03 gait cycle at N = 50 (minutes)
#   make bench-track3d TRACK3D_REF=1     each solve again with Debian's reference BLAS put first
#                                        on the library path for that run alone
# MUMPS's analyses, factorizations and solves are counted by an LD_PRELOAD shim
# (tests/bench/mumps_count.c, one "mumps_count ..." line per run).
# Oracle cases skip with a message when $HYPOLOAD_ORACLE (default ../shared/oracle) is absent.
.PHONY: bench-track3d
TRACK3D_LONG ?= 0
TRACK3D_REF ?= 0
TRACK3D_MA := $(shell $(CC) -print-multiarch 2>/dev/null)
TRACK3D_REF_BLAS := /usr/lib/$(TRACK3D_MA)/blas:/usr/lib/$(TRACK3D_MA)/lapack
$(B)/rel/track3d_bench: tests/bench/track3d_bench.c tests/validation/track_hopper.h $(REL_OBJS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
$(B)/rel/mumps_count.so: tests/bench/mumps_count.c
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) -fPIC -shared $< -o $@ -ldl
bench-track3d: $(B)/rel/track3d_bench $(B)/rel/mumps_count.so $(B)/rel/hypoload
	@sh tools/bench_track3d.sh $(B)/rel/track3d_bench $(B)/rel/hypoload $(abspath $(B)/rel/mumps_count.so) $(TRACK3D_REF_BLAS) $(TRACK3D_LONG) $(TRACK3D_REF)
