# mk/track.mk: tracking validation on oracle case 01 (docs/VALIDATION.md "Tracking").
#   make validate-track              short window (one right stance), N = 10
#   make validate-track-full         the crop window (full gait cycle + margins), N = 50
# The validation binary does not need the study language, so it links without lang/*.o and
# src/lang_cli.o (which also sidesteps a duplicate symbol between lang/builtins.c and src/sx.c).
.PHONY: validate-track validate-track-full
TRACK_REL_OBJS := $(filter-out $(B)/rel/lang/% $(B)/rel/src/lang_cli.o,$(REL_OBJS))
$(B)/rel/track_case01: tests/validation/track_case01.c $(TRACK_REL_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(TRACK_REL_OBJS) -o $@ $(LDLIBS)
validate-track: $(B)/rel/track_case01
	$(B)/rel/track_case01 0.60 1.00 10 3 0 1
validate-track-full: $(B)/rel/track_case01
	$(B)/rel/track_case01 0 0 50 3 0 1
# test_track linked without the study language (see above), for use while the lang symbol
# clash stands: make test-track
TRACK_ASAN_OBJS := $(filter-out $(B)/asan/lang/% $(B)/asan/src/lang_cli.o,$(ASAN_OBJS))
.PHONY: test-track
$(B)/asan/track_unit: tests/unit/test_track.c $(TRACK_ASAN_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(ASAN_CFLAGS) $(CPPFLAGS) $< $(TRACK_ASAN_OBJS) -o $@ -lcmocka $(LDLIBS)
test-track: $(B)/asan/track_unit
	$(B)/asan/track_unit
