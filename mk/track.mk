# mk/track.mk: tracking validation on oracle case 01 (docs/VALIDATION.md "Tracking").
#   make validate-track              short window (one right stance), N = 10
#   make validate-track-full         the crop window (full gait cycle + margins), N = 50
.PHONY: validate-track validate-track-full
$(B)/rel/track_case01: tests/validation/track_case01.c $(REL_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
validate-track: $(B)/rel/track_case01
	$(B)/rel/track_case01 0.60 1.00 10
validate-track-full: $(B)/rel/track_case01
	$(B)/rel/track_case01 0 0 50
