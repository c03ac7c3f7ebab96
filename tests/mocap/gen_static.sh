#!/bin/sh
# gen_static.sh: writes the marker data of the scaling tests (tests/suites/scale_study.sh) from a
# model of known size, hopper2d_markers.osim scaled by the factors below (hypoload scale):
# static_S01.trc, that model held for 0.2 s at 100 Hz in the first pose of the synthetic hop at
# 1 g, and hopS01_1g_01.trc, the same model along the whole hop (its GRF is hop_1g_01_grf.mot);
# each marker is the model's forward kinematics (hypoload bodykin: centre + R (location - mass
# centre), trc_markers.py), in mm. Run from the project root with a built hypoload:
#   sh tests/mocap/gen_static.sh [build/rel/hypoload]
# The truth the suite checks against: pelvis 1.06, femur_r 1.12, tibia_r 0.93 (uniform), mass 70 kg.
set -eu
H=${1:-build/rel/hypoload}
D=tests/mocap
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
"$H" scale $D/hopper2d_markers.osim --scale pelvis=1.06 --scale femur_r=1.12 --scale tibia_r=0.93 --mass 70 \
  -o "$t/truth.osim" >/dev/null
awk 'NR <= 6 { if ($1 ~ /^nRows/) print "nRows=20"; else print; next }
     NR == 7 { print; next }
     NR == 8 { for (i = 0; i < 20; i++) { $1 = sprintf("%.2f", i / 100); OFS = "\t"; print } exit }' \
  studies/hopping_hypogravity/data/hop_1g_01.mot >"$t/static.mot"
"$H" bodykin "$t/truth.osim" --coordinates "$t/static.mot" -o "$t/bk.sto" >/dev/null
"$H" bodykin "$t/truth.osim" --coordinates studies/hopping_hypogravity/data/hop_1g_01.mot -o "$t/bkhop.sto" >/dev/null
python3 "$D/trc_markers.py" "$t/truth.osim" "$t/bk.sto" "$D/static_S01.trc"
python3 "$D/trc_markers.py" "$t/truth.osim" "$t/bkhop.sto" "$D/hopS01_1g_01.trc"
