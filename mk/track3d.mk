# mk/track3d.mk: tracking at 3-D scale (docs/PERFORMANCE.md "Tracking at 3-D scale").
#   make bench-track3d                   6, 10 and 23 coordinates, each with both BLAS:
#       hopper2d bounce (N = 50), case 01 gait cycle (N = 50), case 03 stance 0.6-1.0 s (N = 20)
#   make bench-track3d TRACK3D_LONG=1    adds the case 03 gait cycle at N = 50 (minutes)
# Each solve runs twice with the same binary: with the OpenBLAS it links (see the Makefile's
# BLAS) and with Debian's reference BLAS put first on the library path for that run alone.
# Oracle cases skip with a message when $HYPOLOAD_ORACLE (default ../shared/oracle) is absent.
.PHONY: bench-track3d
TRACK3D_LONG ?= 0
TRACK3D_MA := $(shell $(CC) -print-multiarch 2>/dev/null)
TRACK3D_REF_BLAS := /usr/lib/$(TRACK3D_MA)/blas:/usr/lib/$(TRACK3D_MA)/lapack
$(B)/rel/track3d_bench: tests/bench/track3d_bench.c tests/validation/track_hopper.h $(REL_OBJS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
bench-track3d: $(B)/rel/track3d_bench
	@sh tools/bench_track3d.sh $(B)/rel/track3d_bench $(TRACK3D_REF_BLAS) $(TRACK3D_LONG)
