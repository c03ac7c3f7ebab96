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
