#!/bin/sh
# lab_files.sh: a trial's feet and events from what the lab's files say (issue 24): an
# ExternalLoads file applying plates named grforce1..3 to the feet (two plates under the right
# foot, summed for its events), the same named in the study (foot_forces, event_column), errors at
# the study line of the field at fault, and OpenSim's joint-reaction tutorial trial (oracle case
# 03, skipped without it). Data: tests/trials/lab (gen_lab.sh).
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
S=tests/trials
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

out=$("$HYPOLOAD" check $S/lab.study 2>&1); rc=$?
line() { echo "$out" | grep "^  \[$1\] walk_01: "; }
[ $rc -eq 0 ] && echo "$out" | grep -q "trials data (2 loaded, 0 missing, 0 failed" && ok "lab.study: both trials load" ||
  bad "lab.study: $rc $out"
for c in loads named; do
  line $c | grep -q "2 touchdowns, 2 take-offs, contact 0.64[0-9] s, cycle 1.100 s" &&
    line $c | grep -q "analysis 0.206..1.306 s" &&
    line $c | grep -q "events from grforce1_fy + grforce3_fy (right foot" &&
    ok "[$c] right touchdowns on plates 1 and 3 summed: cycle 1.100 s; the ripple and the negative lobes add no contact" ||
    bad "[$c]: $(line $c)"
done
line loads | grep -q "(right foot, external_loads)" && line named | grep -q "(right foot, foot_forces)" &&
  ok "the source of the events is named" || bad "sources: $out"

# a study on the lab's files; $1: extra condition fields, $2: crop foot
study() {
  printf 'condition "c" {\n  gravity = 1 g0\n%s\n  trials = motion_files("%s/lab/walk_*.mot", grf = "%s/lab/walk_*_grf.mot",\n    crop = touchdown_to_touchdown(before = 0.15 s, foot = "%s"))\n}\n' \
    "$1" "$(pwd)/$S" "$(pwd)/$S" "${2:-right}" > "$T/s.study"
  out=$("$HYPOLOAD" check "$T/s.study" 2>&1); rc=$?
}
study ""
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:4:12: error: trial 'walk_01' (condition 'c'): no vertical force column (...force_vy) for the right foot in '.*walk_01_grf.mot'; name it with the condition's event_column, or the foot's force identifiers with foot_forces or an external_loads file" &&
  ok "no ExternalLoads and no OpenSim names: the error says how to name them" || bad "unnamed: $rc $out"
study '  event_column = "grforce1_fy"'
[ $rc -eq 1 ] && echo "$out" | grep -q "1 touchdowns in 'grforce1_fy' but no touchdown-to-touchdown cycle fits" &&
  ok "event_column = one plate: one touchdown, no cycle" || bad "event_column one plate: $rc $out"
study '  event_column = ["grforce1_fy", "grforce3_fy"]'
[ $rc -eq 0 ] && echo "$out" | grep -q "2 touchdowns.*events from grforce1_fy + grforce3_fy (right foot, event_column)" &&
  ok "event_column = a list: summed" || bad "event_column list: $rc $out"
study '  event_column = "grforce9_fy"'
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:3:18: error: trial 'walk_01' (condition 'c'): event_column: no column 'grforce9_fy' in '.*walk_01_grf.mot' (its force columns: grforce1_fx, grforce1_fy" &&
  ok "event_column naming no column: error at the field, the force columns listed" || bad "event_column missing: $rc $out"
study '  foot_forces.right = "grforce4_f"'
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:3:23: error: .*foot_forces.right: force identifier 'grforce4_f' names no columns of '.*walk_01_grf.mot' (expected grforce4_fx, grforce4_fy, grforce4_fz)" &&
  ok "foot_forces naming no columns: error at the field" || bad "foot_forces missing: $rc $out"
study '  foot_forces.right = "grforce1_fy"'
[ $rc -eq 1 ] && echo "$out" | grep -q "'grforce1_fy' is a column: a force identifier is what its x, y, z columns start with" &&
  ok "foot_forces naming a column: the hint" || bad "foot_forces column: $rc $out"
study '  foot_forces.right = ["grforce1_f", "grforce3_f"]' left
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:3:[0-9]*: error: .*foot_forces names no force on the left foot, whose events crop the trial" &&
  ok "cropping on a foot foot_forces does not name" || bad "left foot: $rc $out"
study "  external_loads = \"$(pwd)/$S/lab/walk_loads.xml\"" left
[ $rc -eq 1 ] && echo "$out" | grep -q "1 touchdowns in 'grforce2_fy'" && ok "external_loads: the left foot's plate" ||
  bad "external_loads left: $rc $out"
sed 's/grforce3_p</grforce7_p</' $S/lab/walk_loads.xml > "$T/bad_loads.xml"
study "  external_loads = \"$T/bad_loads.xml\""
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:3:[0-9]*: error: .*external_loads '.*bad_loads.xml': ExternalForce 'plate3' (line [0-9]*): point_identifier 'grforce7_p' names no columns" &&
  ok "an ExternalLoads identifier absent from the file: error at external_loads" || bad "bad loads: $rc $out"
study "  external_loads = \"$T/none.xml\""
[ $rc -eq 0 ] && echo "$out" | grep -q "not loaded, note: .*external loads file '.*none.xml' does not exist" &&
  ok "a missing ExternalLoads file is a missing file" || bad "missing loads: $rc $out"
study '  lab_rotation = "q90"'
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:3:18: error: condition 'c': lab_rotation must be axis rotations such as \"x-90\"" &&
  ok "a bad lab_rotation: error at the field" || bad "lab_rotation: $rc $out"
study '  foot_forces = {middle = "grforce1_f"}'
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:3:[0-9]*: error: condition 'c': foot_forces must be a record {right = ..., left = ...}" &&
  ok "foot_forces with another key" || bad "foot_forces key: $rc $out"
printf 'condition "c" {\n  gravity = 1 g0\n  trials = motion_files("%s/x.c3d", grf = "%s/lab/walk_01_grf.mot")\n}\n' "$T" "$(pwd)/$S" > "$T/m.study"
: > "$T/x.c3d"
out=$("$HYPOLOAD" check "$T/m.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "motion file '.*x.c3d' is a C3D file: its markers are not the joint angles a trial tracks" &&
  ok "a C3D motion file: refused, saying why" || bad "c3d motion: $rc $out"

# the committed files are what the generator writes
mkdir -p "$T/tests/trials" && cp $S/gen_lab.sh "$T/tests/trials/" && (cd "$T" && sh tests/trials/gen_lab.sh) &&
  diff -r "$T/tests/trials/lab" $S/lab >/dev/null && ok "lab data = gen_lab.sh output" || bad "lab data differ from the generator"

# OpenSim's joint-reaction tutorial trial: its ExternalLoads applies right_foot_force_v* to calcn_r
O=${HYPOLOAD_ORACLE:-../shared/oracle}/03_joint_reaction_gait2392/input
if [ -f "$O/foot_floor_loads.xml" ]; then
  O=$(cd "$O" && pwd)
  printf 'condition "walk" {\n  gravity = 1 g0\n  external_loads = "%s/foot_floor_loads.xml"\n  trials = motion_files("%s/subject01_walk1_Kinematics.sto", grf = "%s/subject01_walk1_grf.mot",\n    crop = touchdown_to_touchdown(before = 0 s))\n}\n' "$O" "$O" "$O" > "$T/jr.study"
  out=$("$HYPOLOAD" check "$T/jr.study" 2>&1); rc=$?
  [ $rc -eq 0 ] && echo "$out" | grep -q "12 touchdowns, 13 take-offs, .*cycle 1.22[0-9] s.*analysis 0.61[0-9]..1.85[0-9] s, events from right_foot_force_vy (right foot, external_loads)" &&
    ok "oracle case 03: events of calcn_r from its ExternalLoads, one stride in the 1.5 s of kinematics" || bad "case 03: $rc $out"
  sed 's/crop = touchdown_to_touchdown(before = 0 s)/crop = touchdown_to_touchdown(before = 0 s, foot = "left")/' "$T/jr.study" > "$T/jl.study"
  out=$("$HYPOLOAD" check "$T/jl.study" 2>&1); rc=$?
  [ $rc -eq 1 ] && echo "$out" | grep -q "12 touchdowns in 'left_foot_force_vy' but no touchdown-to-touchdown cycle fits in 0.5..1.999 s" &&
    ok "oracle case 03: the left foot's column from the ExternalLoads (no left stride inside the kinematics)" ||
    bad "case 03 left: $rc $out"
else
  echo "skip: oracle case 03 absent ($O)"
fi
exit $fail
