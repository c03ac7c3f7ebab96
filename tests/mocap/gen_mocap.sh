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
python3 - "$D/hopper2d_markers.osim" "$t/bk.sto" "$D/hop_1g_01.trc" <<'PY'
import math, re, sys
osim, bk, out = sys.argv[1:]
x = open(osim).read()
com = {b: list(map(float, c.split())) for b, c in re.findall(r'<Body name="(\w+)">\s*<mass>[^<]*</mass>\s*<mass_center>([^<]*)</mass_center>', x)}
marks = [(n, b, list(map(float, l.split()))) for n, b, l in
         re.findall(r'<Marker name="(\w+)">\s*<socket_parent_frame>/bodyset/(\w+)</socket_parent_frame>\s*<location>([^<]*)</location>', x)]
lines = open(bk).read().splitlines()
h = lines.index('endheader')
names = lines[h + 1].split('\t')
rows = [list(map(float, l.split())) for l in lines[h + 2:] if l.strip()]
col = {n: i for i, n in enumerate(names)}
def rot(a, b, c):  # body-fixed X-Y-Z: R = Rx(a) Ry(b) Rz(c)
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx = [[1, 0, 0], [0, ca, -sa], [0, sa, ca]]
    ry = [[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]]
    rz = [[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]]
    mm = lambda p, q: [[sum(p[i][k] * q[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mm(mm(rx, ry), rz)
with open(out, 'w') as f:
    n, nm = len(rows), len(marks)
    f.write('PathFileType\t4\t(X/Y/Z)\thop_1g_01.trc\n')
    f.write('DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n')
    f.write('100\t100\t%d\t%d\tmm\t100\t1\t%d\n' % (n, nm, n))
    f.write('Frame#\tTime\t' + '\t\t\t'.join(m[0] for m in marks) + '\n')
    f.write('\t\t' + '\t'.join('X%d\tY%d\tZ%d' % (k + 1, k + 1, k + 1) for k in range(nm)) + '\n\n')
    for i, r in enumerate(rows):
        vals = []
        for name, b, loc in marks:
            p = [r[col[b + '_' + a]] for a in 'XYZ']
            R = rot(*(math.radians(r[col[b + '_O' + a]]) for a in 'xyz'))
            d = [loc[k] - com[b][k] for k in range(3)]
            g = [p[k] + sum(R[k][j] * d[j] for j in range(3)) for k in range(3)]
            vals.append('\t\t' if name == 'thigh_r' and i % 4 == 3 else '\t'.join('%.4f' % (1000 * v) for v in g))
        f.write('%d\t%.5f\t%s\n' % (i + 1, r[0], '\t'.join(vals)))
PY
echo "wrote $D/hopper2d_markers.osim $D/hop_1g_01.trc $D/hop_1g_01_grf.mot"
