# mk/track.mk: tracking validation on oracle case 01 (docs/VALIDATION.md "Tracking").
#   make validate-track              short window (one right stance), N = 10
#   make validate-track-full         the crop window (full gait cycle + margins), N = 50
# The validation and benchmark binaries link every library object (the lang symbol clash that
# once kept lang/ out is gone; other modules now call the language).
.PHONY: validate-track validate-track-full
TRACK_REL_OBJS := $(REL_OBJS)
$(B)/rel/track_case01: tests/validation/track_case01.c $(TRACK_REL_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(TRACK_REL_OBJS) -o $@ $(LDLIBS)
validate-track: $(B)/rel/track_case01
	$(B)/rel/track_case01 0.60 1.00 10 3 0 1
validate-track-full: $(B)/rel/track_case01
	$(B)/rel/track_case01 0 0 50 3 0 1
# make test-track: the tracking unit tests only
TRACK_ASAN_OBJS := $(ASAN_OBJS)
.PHONY: test-track
$(B)/asan/track_unit: tests/unit/test_track.c $(TRACK_ASAN_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(ASAN_CFLAGS) $(CPPFLAGS) $< $(TRACK_ASAN_OBJS) -o $@ -lcmocka $(LDLIBS)
test-track: $(B)/asan/track_unit $(B)/asan/tests/test_track_contact
	$(B)/asan/track_unit && $(B)/asan/tests/test_track_contact
# Benchmark (docs/PERFORMANCE.md "Tracking"): hopper2d, synthetic bounce, contact spheres and
# muscles, N = 50, one guess:  make bench-track [BENCH_TRACK_ARGS="N MUSCLES CODEGEN BOUNCE T"]
.PHONY: bench-track
BENCH_TRACK_ARGS ?= 50 1 1 0.25 0.5
$(B)/rel/track_bench: tests/validation/track_bench.c tests/validation/track_hopper.h $(TRACK_REL_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(TRACK_REL_OBJS) -o $@ $(LDLIBS)
bench-track: $(B)/rel/track_bench
	$(B)/rel/track_bench $(BENCH_TRACK_ARGS)
