#!/bin/sh
# bodykin.sh: `hypoload bodykin` (OpenSim BodyKinematics layout) on ../shared/oracle case 07
# (double pendulum, model/double_pendulum.osim as its MANIFEST says): mass-centre positions
# against the closed form of a double pendulum, computed here from the coordinates and the
# model's lengths; plus error cases.
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
C=$O/07_double_pendulum_point_kinematics
t=${TMPDIR:-/tmp}/hl_bodykin_$$
mkdir -p "$t"
"$HYPOLOAD" bodykin $C/model/double_pendulum.osim --coordinates $C/input/double_pendulum_run.sto \
  --speeds $C/input/double_pendulum_run.sto -o "$t/bk.sto" || fail=1
if python3 - "$C" "$t" <<'PY'
import math, re, sys
C, t = sys.argv[1], sys.argv[2]
def table(p):
    lines = open(p).read().splitlines()
    h = lines.index('endheader')
    names = lines[h + 1].split()
    return lines[:h], names, [list(map(float, l.split())) for l in lines[h + 2:] if l.strip()]
# lengths from the model: each rod's joint frame is <location> above the rod origin (3.x layout)
osim = open(C + '/model/double_pendulum.osim').read()
locs = [float(m.split()[1]) for m in re.findall(r'<location>([^<]*)</location>', osim)]
assert len(locs) == 2, locs
coms = re.findall(r'<mass_center>([^<]*)</mass_center>', osim)
assert all(list(map(float, c.split())) == [0, 0, 0] for c in coms), coms
L1, L2 = locs
_, qn, qr = table(C + '/input/double_pendulum_run.sto')
hdr, on, orows = table(t + '/bk.sto')
_, vn, vrows = table(t + '/bk_vel.sto')
assert 'inDegrees=yes' in hdr and on[:7] == ['time', 'rod1_X', 'rod1_Y', 'rod1_Z', 'rod1_Ox', 'rod1_Oy', 'rod1_Oz'], (hdr, on)
assert len(orows) == len(qr) == 2001
i1, i2, u1, u2 = qn.index('q1'), qn.index('q2'), qn.index('q1_u'), qn.index('q2_u')
c = {n: on.index(n) for n in on}
emax = omax = vmax = 0
for a, o, v in zip(qr, orows, vrows):
    q1, q2 = math.radians(a[i1]), math.radians(a[i2])
    w1, w2 = math.radians(a[u1]), math.radians(a[u1] + a[u2])
    # p = Rz(q) (0, -L, 0) = (L sin q, -L cos q)
    x1, y1 = L1 * math.sin(q1), -L1 * math.cos(q1)
    x2, y2 = x1 + L2 * math.sin(q1 + q2), y1 - L2 * math.cos(q1 + q2)
    vx1, vy1 = L1 * math.cos(q1) * w1, L1 * math.sin(q1) * w1
    vx2, vy2 = vx1 + L2 * math.cos(q1 + q2) * w2, vy1 + L2 * math.sin(q1 + q2) * w2
    for want, name in ((x1, 'rod1_X'), (y1, 'rod1_Y'), (0, 'rod1_Z'), (x2, 'rod2_X'), (y2, 'rod2_Y'), (0, 'rod2_Z'),
                       ((x1 + x2) / 2, 'center_of_mass_X'), ((y1 + y2) / 2, 'center_of_mass_Y')):
        emax = max(emax, abs(o[c[name]] - want))
    for want, name in ((a[i1], 'rod1_Oz'), (a[i1] + a[i2], 'rod2_Oz'), (0, 'rod1_Ox'), (0, 'rod2_Oy')):
        omax = max(omax, abs(o[c[name]] - want))
    for want, name in ((vx1, 'rod1_X'), (vy1, 'rod1_Y'), (vx2, 'rod2_X'), (vy2, 'rod2_Y'),
                       (a[u1], 'rod1_Oz'), (a[u1] + a[u2], 'rod2_Oz')):
        vmax = max(vmax, abs(v[c[name]] - want))
print('max |position error| %.3g m, |angle error| %.3g deg, |velocity error| %.3g' % (emax, omax, vmax))
sys.exit(0 if emax < 1e-9 and omax < 1e-9 and vmax < 1e-9 else 1)
PY
then echo "ok: case 07 mass centres, angles and velocities match the closed-form double pendulum (1e-9)"
else echo "FAIL: case 07 closed form"; fail=1; fi
# OpenSim's own PointKinematics of rod2's origin (= its mass centre), tolerance of the MANIFEST
python3 - "$C/reference/double_pendulum_PointKinematics_COM_pos.sto" "$t/bk.sto" <<'PY' && echo "ok: rod2 mass centre matches OpenSim's PointKinematics (1e-7 m)" || { echo "FAIL: PointKinematics reference"; fail=1; }
import sys
def table(p):
    l = open(p).read().splitlines(); h = l.index('endheader')
    return l[h + 1].split(), [list(map(float, x.split())) for x in l[h + 2:] if x.strip()]
rn, rr = table(sys.argv[1]); on, orr = table(sys.argv[2])
ix = [on.index('rod2_' + a) for a in 'XYZ']
e = max(abs(o[ix[k]] - r[1 + k]) for r, o in zip(rr, orr) for k in range(3))
print('max |diff| vs OpenSim %.3g m' % e)
sys.exit(0 if len(rr) == len(orr) and e < 1e-7 else 1)
PY

expect() { # description pattern command...
  what=$1; shift; pat=$1; shift
  out=$("$@" 2>&1); rc=$?
  if [ $rc -eq 1 ] && echo "$out" | grep -q -- "$pat"; then echo "ok: $what"; else echo "FAIL: $what (exit $rc): $out"; fail=1; fi
}
sed -e 's/\tq2\t/\tq9\t/' $C/input/double_pendulum_run.sto > "$t/renamed.sto"
expect "coordinate missing" "no column for coordinate 'q2'" "$HYPOLOAD" bodykin $C/model/double_pendulum.osim --coordinates "$t/renamed.sto" -o "$t/x.sto"
expect "missing coordinates file" "cannot" "$HYPOLOAD" bodykin $C/model/double_pendulum.osim --coordinates "$t/none.sto" -o "$t/x.sto"
expect "missing model file" "none.osim" "$HYPOLOAD" bodykin "$t/none.osim" --coordinates $C/input/double_pendulum_run.sto -o "$t/x.sto"
head -20 $C/input/double_pendulum_run.sto > "$t/short.sto"
expect "speeds with other rows" "rows, expected" "$HYPOLOAD" bodykin $C/model/double_pendulum.osim --coordinates $C/input/double_pendulum_run.sto --speeds "$t/short.sto" -o "$t/x.sto"
rm -rf "$t"
exit $fail
