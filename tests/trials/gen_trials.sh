#!/bin/sh
# gen_trials.sh: writes the tiny hopping trials of tests/trials/ (run from the project root:
# sh tests/trials/gen_trials.sh). Each trial is 1.2 s at 50 Hz: a right-leg hop with contacts
# (half sines of vertical GRF) every 1/f s, lasting `contact` s, with the body-weight-support
# system's load cell recorded as a GRF column (bwss_force_vy); the kinematics follow the hop.
# A "flat" trial has no contact at all (no detectable event: an error in `hypoload check`).
set -eu
D=tests/trials/data
mkdir -p "$D"
# name, hop frequency (Hz), contact time (s), peak GRF (N), support force (N), first touchdown (s)
gen() {
  awk -v name="$1" -v f="$2" -v ct="$3" -v pk="$4" -v sup="$5" -v td0="$6" -v dir="$D" 'BEGIN {
    pi = atan2(0, -1); n = 61; dt = 0.02
    kin = dir "/" name ".mot"; grf = dir "/" name "_grf.mot"
    printf "%s\nversion=1\nnRows=%d\nnColumns=5\ninDegrees=yes\nendheader\n", name, n > kin
    printf "time\tpelvis_ty\thip_flexion_r\tknee_angle_r\tankle_angle_r\n" > kin
    printf "%s_grf\nversion=1\nnRows=%d\nnColumns=5\ninDegrees=no\nendheader\n", name, n > grf
    printf "time\tground_force_vx\tground_force_vy\tground_force_vz\tbwss_force_vy\n" > grf
    for (i = 0; i < n; i++) {
      t = i * dt; ph = t - td0; c = ph * f - int(ph * f)
      if (c < 0) c = 1 + c
      tc = c / f; fy = (pk > 0 && tc < ct) ? pk * sin(pi * tc / ct) : 0
      printf "%.4f\t%.5f\t%.4f\t%.4f\t%.4f\n", t, 0.95 - 0.05 * cos(2 * pi * f * ph), 20 + 10 * sin(2 * pi * f * ph),
             -30 - 20 * sin(2 * pi * f * ph), 5 * cos(2 * pi * f * ph) >> kin
      printf "%.4f\t%.3f\t%.3f\t%.3f\t%.3f\n", t, 0.05 * fy, fy, 0.01 * fy, sup >> grf
    }
  }'
}
gen hop_moon_01 1.6 0.40 900 560 0.19
gen hop_moon_02 1.5 0.42 880 560 0.20
gen hop_earth_01 2.2 0.25 2100 0 0.17
gen flat_01 2.0 0.30 0 0 0.10
