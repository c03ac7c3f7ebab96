#!/bin/sh
# tree.sh: models whose joints are written either way round (tests/models): `hypoload id` gives
# the same generalized forces for a knee written forwards and reversed, and for a knee-implant
# model written as published (the femoral component the child of three joints) and written from
# ground outwards, and for an OpenSim 3.x knee with <reverse>true</reverse> (read with parent and
# child swapped, as OpenSim 3.x builds it); `inspect` shows the reversed joints; loops, bodies not connected to ground
# and unsupported constraints are refused by name and line. Needs no oracle data.
set -u
fail=0
M=tests/models
t=${TMPDIR:-/tmp}/hl_tree_$$
mkdir -p "$t"
# a motion: smooth coordinates in degrees (pf_angle left out: computed from its coupler)
awk 'BEGIN {
  n = 101; print "Coordinates"; print "version=1"; print "nRows=" n; print "nColumns=5"; print "inDegrees=yes"; print "endheader"
  print "time\thip_flexion\thip_adduction\thip_rotation\tknee_angle"
  for (i = 0; i < n; i++) { s = i / 100.0
    printf "%.2f\t%.10f\t%.10f\t%.10f\t%.10f\n", s, 30 * sin(6.2832 * s), 8 * cos(6.2832 * s), 5 * sin(12.566 * s), -60 + 55 * cos(6.2832 * s) }
}' > "$t/q.mot"
# a load on the tibia (force, point, torque in ground)
awk 'BEGIN {
  n = 101; print "loads"; print "version=1"; print "nRows=" n; print "nColumns=10"; print "inDegrees=yes"; print "endheader"
  print "time\tf_vx\tf_vy\tf_vz\tf_px\tf_py\tf_pz\tf_tx\tf_ty\tf_tz"
  for (i = 0; i < n; i++) { s = i / 100.0
    printf "%.2f\t%.6f\t%.6f\t%.6f\t%.6f\t%.6f\t%.6f\t%.6f\t%.6f\t%.6f\n", s, 40 * sin(3 * s), 300 + 200 * s, -20, 0.02, 0.1 + 0.2 * s, 0.03, 1, -2, 0.5 * s }
}' > "$t/f.mot"
cat > "$t/loads.xml" <<XML
<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><ExternalLoads name="tibia_load"><objects>
<ExternalForce name="tibia_force"><applied_to_body>tibia</applied_to_body>
<force_expressed_in_body>ground</force_expressed_in_body><point_expressed_in_body>ground</point_expressed_in_body>
<force_identifier>f_v</force_identifier><point_identifier>f_p</point_identifier><torque_identifier>f_t</torque_identifier>
</ExternalForce></objects><datafile>f.mot</datafile></ExternalLoads></OpenSimDocument>
XML
same() { # description a.osim b.osim
  "$HYPOLOAD" id "$2" --coordinates "$t/q.mot" --loads "$t/loads.xml" -o "$t/a.sto" 2>"$t/a.err" &&
  "$HYPOLOAD" id "$3" --coordinates "$t/q.mot" --loads "$t/loads.xml" -o "$t/b.sto" 2>"$t/b.err" || { echo "FAIL: $1: id failed"; cat "$t/a.err" "$t/b.err"; fail=1; return; }
  if python3 tests/tools/sto_compare.py "$t/a.sto" "$t/b.sto" --tol 1e-9 > "$t/cmp.txt" &&
     [ "$(sed -n '/^endheader/{n;p;q}' "$t/a.sto")" = "$(sed -n '/^endheader/{n;p;q}' "$t/b.sto")" ] &&
     grep -q "knee_angle_moment" "$t/a.sto"; then echo "ok: $1 (max |diff| <= 1e-9)"
  else echo "FAIL: $1"; cat "$t/cmp.txt"; fail=1; fi
}
same "reversed knee: same ID as forward" $M/knee_forward.osim $M/knee_reversed.osim
same "knee implant as published: same ID as written forwards" $M/knee_implant_forward.osim $M/knee_implant.osim
grep -q "pf_angle.*coupler" "$t/b.err" && echo "ok: coupled pf_angle of a reversed joint from its coupler" || { echo "FAIL: coupler warning"; cat "$t/b.err"; fail=1; }
same "OpenSim 3.x <reverse>true</reverse> knee (roles swapped): same ID as forward" $M/knee_forward.osim $M/knee3x_reverse.osim
grep -q "knee3x_reverse.osim:23: warning: <CustomJoint name=\"knee\">: <reverse>true</reverse> (OpenSim 3.x): read as the joint from 'tibia' to 'femur'" "$t/b.err" &&
  echo "ok: the 3.x reversed joint is named in a warning" || { echo "FAIL: 3.x reverse warning"; cat "$t/b.err"; fail=1; }
# without the swap the 3.x file is another leg: the flag is really read
sed 's|<reverse>true</reverse>|<reverse>false</reverse>|' $M/knee3x_reverse.osim > "$t/k3f.osim"
if "$HYPOLOAD" id "$t/k3f.osim" --coordinates "$t/q.mot" --loads "$t/loads.xml" -o "$t/c.sto" 2>/dev/null &&
   ! python3 tests/tools/sto_compare.py "$t/a.sto" "$t/c.sto" --tol 1e-3 >/dev/null; then echo "ok: the same file with <reverse>false</reverse> differs"
else echo "FAIL: <reverse> changes nothing"; fail=1; fi

# reversed Ball and Free joints. samebody: the same body kinematics (bodykin) from two models and
# their motions; idcols: the same generalized forces in the named columns.
samebody() { # description a.osim qa.mot b.osim qb.mot
  "$HYPOLOAD" bodykin "$2" --coordinates "$3" -o "$t/ka.sto" 2>"$t/a.err" &&
  "$HYPOLOAD" bodykin "$4" --coordinates "$5" -o "$t/kb.sto" 2>"$t/b.err" || { echo "FAIL: $1: bodykin failed"; cat "$t/a.err" "$t/b.err"; fail=1; return; }
  if python3 tests/tools/sto_compare.py "$t/ka.sto" "$t/kb.sto" --tol 1e-9 > "$t/cmp.txt" && grep -q "tibia_X" "$t/ka.sto"; then echo "ok: $1 (max |diff| <= 1e-9)"
  else echo "FAIL: $1"; cat "$t/cmp.txt"; fail=1; fi
}
# a motion with the knee's three rotations (degrees)
awk 'BEGIN {
  n = 101; print "Coordinates"; print "version=1"; print "nRows=" n; print "nColumns=7"; print "inDegrees=yes"; print "endheader"
  print "time\thip_flexion\thip_adduction\thip_rotation\tknee_x\tknee_y\tknee_angle"
  for (i = 0; i < n; i++) { s = i / 100.0
    printf "%.2f\t%.10f\t%.10f\t%.10f\t%.10f\t%.10f\t%.10f\n", s, 30 * sin(6.2832 * s), 8 * cos(6.2832 * s), 5 * sin(12.566 * s), 12 * sin(9.42 * s), -7 * cos(6.2832 * s), -60 + 55 * cos(6.2832 * s) }
}' > "$t/qb.mot"
same_q() { # description a.osim b.osim motion
  "$HYPOLOAD" id "$2" --coordinates "$4" --loads "$t/loads.xml" -o "$t/a.sto" 2>"$t/a.err" &&
  "$HYPOLOAD" id "$3" --coordinates "$4" --loads "$t/loads.xml" -o "$t/b.sto" 2>"$t/b.err" || { echo "FAIL: $1: id failed"; cat "$t/a.err" "$t/b.err"; fail=1; return; }
  if python3 tests/tools/sto_compare.py "$t/a.sto" "$t/b.sto" --tol 1e-9 > "$t/cmp.txt" && grep -q "knee_x_moment" "$t/a.sto"; then echo "ok: $1 (max |diff| <= 1e-9)"
  else echo "FAIL: $1"; cat "$t/cmp.txt"; fail=1; fi
}
same_q "reversed BallJoint knee: same ID as its forward inverse" $M/ball_forward.osim $M/ball_reversed.osim "$t/qb.mot"
samebody "reversed BallJoint knee: same body kinematics" $M/ball_forward.osim "$t/qb.mot" $M/ball_reversed.osim "$t/qb.mot"
# the Free hip: free_reversed.osim's coordinates give femur_hip -> ground_hip; the forward model
# gets the inverse pose, R' = R^T (body-fixed XYZ angles of R^T), p' = -R^T p
python3 - "$t" <<'PY'
import math, sys
d = sys.argv[1]
def rx(a): c, s = math.cos(a), math.sin(a); return [[1, 0, 0], [0, c, -s], [0, s, c]]
def ry(a): c, s = math.cos(a), math.sin(a); return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
def rz(a): c, s = math.cos(a), math.sin(a); return [[c, -s, 0], [s, c, 0], [0, 0, 1]]
def mul(A, B): return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
head = ["Coordinates", "version=1", "nRows=101", "nColumns=8", "inDegrees=no", "endheader",
        "time\thip_flexion\thip_adduction\thip_rotation\thip_tx\thip_ty\thip_tz\tknee_angle"]
rows_r, rows_f = [], []
for i in range(101):
    s = i / 100.0
    a, b, c = 0.5 * math.sin(6.2832 * s), 0.14 * math.cos(6.2832 * s), 0.09 * math.sin(12.566 * s)
    p = [0.05 * math.sin(3.1416 * s), -0.9 + 0.03 * math.cos(6.2832 * s), 0.02 * s]
    k = math.radians(-60 + 55 * math.cos(6.2832 * s))
    R = mul(mul(rx(a), ry(b)), rz(c))
    Rt = [[R[j][i2] for j in range(3)] for i2 in range(3)]
    q = [-sum(Rt[r][m] * p[m] for m in range(3)) for r in range(3)]
    b2 = math.asin(max(-1.0, min(1.0, Rt[0][2])))
    a2, c2 = math.atan2(-Rt[1][2], Rt[2][2]), math.atan2(-Rt[0][1], Rt[0][0])
    rows_r.append([s, a, b, c] + p + [k])
    rows_f.append([s, a2, b2, c2] + q + [k])
for name, rows in (("qfr.mot", rows_r), ("qff.mot", rows_f)):
    with open(d + "/" + name, "w") as f:
        f.write("\n".join(head) + "\n")
        for r in rows: f.write("\t".join("%.2f" % r[0] if j == 0 else "%.15g" % r[j] for j in range(len(r))) + "\n")
PY
samebody "reversed FreeJoint hip (ground its child): same body kinematics as the forward one" \
  $M/free_forward.osim "$t/qff.mot" $M/free_reversed.osim "$t/qfr.mot"
# the knee and patella loads are the same physics; the hip's own columns are other coordinates. The
# inverse pose is another function of time, so the splined derivatives agree to the sampling only.
"$HYPOLOAD" id $M/free_forward.osim --coordinates "$t/qff.mot" --loads "$t/loads.xml" -o "$t/a.sto" 2>"$t/a.err" &&
"$HYPOLOAD" id $M/free_reversed.osim --coordinates "$t/qfr.mot" --loads "$t/loads.xml" -o "$t/b.sto" 2>"$t/b.err" &&
awk 'FNR == 1 { f++ } /^endheader/ { h[f] = 1; next } h[f] == 1 { for (c = 1; c <= NF; c++) if ($c == "knee_angle_moment" || $c == "pf_angle_moment") k[f, c] = 1; h[f] = 2; next }
     h[f] == 2 { r[f]++; for (c = 1; c <= NF; c++) if (k[f, c]) v[f, r[f], ++m[f, r[f]]] = $c }
     END { bad = 0; for (i = 2; i < r[1]; i++) for (j = 1; j <= m[1, i]; j++) { e = v[1, i, j] - v[2, i, j]; if (e < 0) e = -e; if (e > mx) mx = e }
           printf "max |diff| %.2g N m\n", mx; exit !(r[1] == r[2] && r[1] > 50 && mx < 1e-2) }' "$t/a.sto" "$t/b.sto" > "$t/cmp.txt" &&
  echo "ok: reversed FreeJoint hip: the same knee and patella moments ($(cat "$t/cmp.txt"))" || { echo "FAIL: reversed FreeJoint ID"; cat "$t/cmp.txt" "$t/a.err" "$t/b.err"; fail=1; }

expect() { # description pattern command...
  what=$1; shift; pat=$1; shift
  out=$("$@" 2>&1); rc=$?
  if [ $rc -eq 1 ] && echo "$out" | grep -q -- "$pat"; then echo "ok: $what"; else echo "FAIL: $what (exit $rc): $out"; fail=1; fi
}
"$HYPOLOAD" inspect $M/knee_implant.osim > "$t/i.txt" 2>&1
grep -q "knee  *CustomJoint  *tibial_tray -> femoral_component  \[knee_angle\]  reversed (the tree runs femoral_component -> tibial_tray)" "$t/i.txt" &&
  echo "ok: inspect shows the reversed knee" || { echo "FAIL: inspect"; cat "$t/i.txt"; fail=1; }
# an OpenSim 4 joint with <reverse>true</reverse>: refused (OpenSim 4 has no such joint)
sed 's|<socket_parent_frame>femur_knee</socket_parent_frame>|<reverse>true</reverse><socket_parent_frame>femur_knee</socket_parent_frame>|' $M/knee_forward.osim > "$t/rev4.osim"
expect "a 4.x joint with <reverse>true</reverse> is refused by name and line" \
  "rev4.osim:2[0-9]: <CustomJoint name=\"knee\">: <reverse>true</reverse> in an OpenSim 4 joint is not read" "$HYPOLOAD" inspect "$t/rev4.osim"
# a loop: the patella also welded to the tibia
sed -e 's|</objects></JointSet>|<WeldJoint name="patella_tibia"><socket_parent_frame>/bodyset/tibia</socket_parent_frame><socket_child_frame>/bodyset/patella</socket_child_frame></WeldJoint>\n</objects></JointSet>|' \
  $M/knee_forward.osim > "$t/loop.osim"
expect "a loop is refused naming the joint and its line" \
  "loop.osim:4[0-9]: <WeldJoint name=\"patella_tibia\">: the joint closes a kinematic loop: its parent 'tibia' (reached through joint 'knee', line 2[0-9])" \
  "$HYPOLOAD" inspect "$t/loop.osim"
sed -e 's|</objects></BodySet>|<Body name="cup"><mass>1</mass></Body>\n</objects></BodySet>|' $M/knee_forward.osim > "$t/detached.osim"
expect "a body not connected to ground is refused naming it" "detached.osim:1[0-9]: <Body name=\"cup\">: the body is not connected to ground" \
  "$HYPOLOAD" inspect "$t/detached.osim"
sed -e 's|<ConstraintSet><objects>|<ConstraintSet><objects>\n<ConstantDistanceConstraint name="patellar_ligament"><isEnforced>true</isEnforced><socket_body_1>/bodyset/patella</socket_body_1><socket_body_2>/bodyset/tibia</socket_body_2><location_body_1>0 -0.02 0</location_body_1><location_body_2>0.03 -0.05 0</location_body_2><constant_distance>0.05</constant_distance></ConstantDistanceConstraint>|' \
  $M/knee_implant.osim > "$t/ligament.osim"
expect "a ConstantDistanceConstraint is refused by name and line" \
  "ligament.osim:[0-9]*: <ConstantDistanceConstraint name=\"patellar_ligament\">: ConstantDistanceConstraint is not supported yet" \
  "$HYPOLOAD" id "$t/ligament.osim" --coordinates "$t/q.mot"
rm -rf "$t"
exit $fail
