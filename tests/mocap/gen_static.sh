#!/bin/sh
# gen_static.sh: writes the marker data of the scaling tests (tests/suites/scale_study.sh) from a
# model of known size, hopper2d_markers.osim scaled by the factors below (hypoload scale):
# static_S01.trc, that model held for 0.2 s at 100 Hz in the first pose of the synthetic hop at
# 1 g, and hopS01_1g_01.trc, the same model along the whole hop (its GRF is hop_1g_01_grf.mot);
# each marker is the model's forward kinematics (hypoload bodykin: centre + R (location - mass
# centre), as gen_mocap.sh), in mm. Run from the project root with a built hypoload:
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
cat >"$t/trc.py" <<'PY'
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
    f.write('PathFileType\t4\t(X/Y/Z)\t%s\n' % out.split('/')[-1])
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
            vals.append('\t'.join('%.4f' % (1000 * v) for v in g))
        f.write('%d\t%.5f\t%s\n' % (i + 1, r[0], '\t'.join(vals)))
PY
python3 "$t/trc.py" "$t/truth.osim" "$t/bk.sto" "$D/static_S01.trc"
python3 "$t/trc.py" "$t/truth.osim" "$t/bkhop.sto" "$D/hopS01_1g_01.trc"
