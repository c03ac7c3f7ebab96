# mk/model_knot.mk: the spline-knot evidence of docs/TRACKING.md "Spline knots":
#   make probe-knee-knot [KNOT_ARGS="T KNOT"]   one-sided derivatives of the knee_r splines at
#   their knots, exact and smoothed, and the inverse dynamics' d tau / d knee_angle_r across
#   the -10 deg knot at the IK pose of t = 0.683 s (oracle case 01)
.PHONY: probe-knee-knot
KNOT_ARGS ?= 0.6829 -0.174533
$(B)/rel/knee_knot: tests/validation/knee_knot.c $(REL_OBJS) $(HEADERS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) $< $(REL_OBJS) -o $@ $(LDLIBS)
probe-knee-knot: $(B)/rel/knee_knot
	$(B)/rel/knee_knot $(KNOT_ARGS)
