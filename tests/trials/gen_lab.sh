#!/bin/sh
# gen_lab.sh: writes the lab-file trial of tests/trials/lab/ (run from the project root:
# sh tests/trials/gen_lab.sh). A 2.4 s walk at 100 Hz over three force plates whose columns are
# named grforce1_fx ... grforce3_tz (not OpenSim's ground_force_v*), applied to the feet by an
# ExternalLoads file: plate 1 and plate 3 load calcn_r (right touchdowns at 0.20 s on plate 1 and
# 1.30 s on plate 3), plate 2 loads calcn_l (left touchdown at 0.75 s). Each stance is a 700 N
# half sine with the small negative lobes (-8 N) a low-pass filter leaves on each side of it, and
# the right foot's first stance ends with a ripple about the threshold (down to 17 N, up to 23 N)
# that the hysteresis must not take for a second contact.
set -eu
D=tests/trials/lab
mkdir -p "$D"
awk -v dir="$D" 'BEGIN {
  pi = atan2(0, -1); n = 241; dt = 0.01
  kin = dir "/walk_01.mot"; grf = dir "/walk_01_grf.mot"
  printf "walk_01\nversion=1\nnRows=%d\nnColumns=4\ninDegrees=yes\nendheader\n", n > kin
  printf "time\tpelvis_tx\thip_flexion_r\thip_flexion_l\n" > kin
  printf "walk_01_grf\nversion=1\nnRows=%d\nnColumns=28\ninDegrees=no\nendheader\ntime", n > grf
  for (p = 1; p <= 3; p++) {
    split("fx fy fz px py pz tx ty tz", c, " ")
    for (k = 1; k <= 9; k++) printf "\tgrforce%d_%s", p, c[k] > grf
  }
  printf "\n" > grf
  td[1] = 0.20; td[2] = 0.75; td[3] = 1.30; st = 0.65; x0[1] = 0.3; x0[2] = 0.9; x0[3] = 1.5
  for (i = 0; i < n; i++) {
    t = i * dt
    printf "%.4f\t%.5f\t%.4f\t%.4f\n", t, 1.2 * t, 25 * sin(2 * pi * t / 1.1), -25 * sin(2 * pi * t / 1.1) >> kin
    printf "%.4f", t >> grf
    for (p = 1; p <= 3; p++) {
      ph = (t - td[p]) / st; fy = 0
      if (ph >= 0 && ph <= 1) fy = 700 * sin(pi * ph)
      else if (ph > -0.08 && ph < 0) fy = -8 * sin(pi * -ph / 0.08)
      else if (ph > 1 && ph < 1.08) fy = -8 * sin(pi * (ph - 1) / 0.08)
      if (p == 1 && t > 0.79 && t < 0.86) fy = (t < 0.825) ? 17 : 23
      if (p == 1 && t >= 0.86 && t < 0.88) fy = 10
      px = (ph >= 0 && ph <= 1) ? x0[p] + 0.2 * ph : 0
      printf "\t%.4f\t%.4f\t%.4f\t%.5f\t0\t%.5f\t0\t%.4f\t0", 0.1 * fy, fy, 0.02 * fy, px, (p == 2 ? -0.1 : 0.1) * (fy > 20), 0.001 * fy >> grf
    }
    printf "\n" >> grf
  }
}'
cat > "$D/walk_loads.xml" <<'XML'
<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="walk_loads">
    <objects>
      <ExternalForce name="plate1">
        <applied_to_body>calcn_r</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>ground</point_expressed_in_body>
        <force_identifier>grforce1_f</force_identifier>
        <point_identifier>grforce1_p</point_identifier>
        <torque_identifier>grforce1_t</torque_identifier>
      </ExternalForce>
      <ExternalForce name="plate2">
        <applied_to_body>calcn_l</applied_to_body>
        <force_identifier>grforce2_f</force_identifier>
        <point_identifier>grforce2_p</point_identifier>
        <torque_identifier>grforce2_t</torque_identifier>
      </ExternalForce>
      <ExternalForce name="plate3">
        <applied_to_body>calcn_r</applied_to_body>
        <force_identifier>grforce3_f</force_identifier>
        <point_identifier>grforce3_p</point_identifier>
        <torque_identifier>grforce3_t</torque_identifier>
      </ExternalForce>
    </objects>
    <datafile>walk_01_grf.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
XML
