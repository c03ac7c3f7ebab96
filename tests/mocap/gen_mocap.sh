#!/bin/sh
# gen_mocap.sh: writes the marker data of tests/mocap/ (run from the project root with a built
# hypoload: sh tests/mocap/gen_mocap.sh [build/rel/hypoload]). The model hopper2d_markers.osim is
# the bundled hopper2d with six markers more (two each on the pelvis, the right thigh and shank;
# the foot has six already); the markers of hop_1g_01.trc are that model's forward kinematics
# (hypoload bodykin: each body's mass centre and X-Y-Z angles, then marker = centre + R (location
# - mass centre)) along the synthetic participant's hop at 1 g
# (studies/hopping_hypogravity/data/hop_1g_01.mot), in mm at 100 Hz, every 4th frame blank for
# one thigh marker (a missing marker drops out of its frame's problem).
set -eu
H=${1:-build/rel/hypoload}
D=tests/mocap
SRC=studies/hopping_hypogravity/data
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
awk '{ print }
/<MarkerSet name="markerset">/ { getline; print
  n = split("asis_r pelvis 0.01 0.02 0.08|psis_r pelvis -0.15 0.04 0.05|thigh_r femur_r 0.03 -0.2 0.06|knee_r femur_r 0.0 -0.38 0.05|shank_r tibia_r 0.03 -0.2 0.05|ankle_r tibia_r -0.01 -0.40 0.04", m, "|")
  for (i = 1; i <= n; i++) { split(m[i], f, " ")
    printf "\t\t\t\t<Marker name=\"%s\">\n\t\t\t\t\t<socket_parent_frame>/bodyset/%s</socket_parent_frame>\n", f[1], f[2]
    printf "\t\t\t\t\t<location>%s %s %s</location>\n\t\t\t\t\t<fixed>false</fixed>\n\t\t\t\t</Marker>\n", f[3], f[4], f[5] } }' \
  stdlib/models/hopper2d.osim >"$D/hopper2d_markers.osim"
"$H" bodykin "$D/hopper2d_markers.osim" --coordinates "$SRC/hop_1g_01.mot" -o "$t/bk.sto" >/dev/null
cp "$SRC/hop_1g_01_grf.mot" "$D/hop_1g_01_grf.mot"
python3 "$D/trc_markers.py" "$D/hopper2d_markers.osim" "$t/bk.sto" "$D/hop_1g_01.trc" thigh_r
echo "wrote $D/hopper2d_markers.osim $D/hop_1g_01.trc $D/hop_1g_01_grf.mot"
