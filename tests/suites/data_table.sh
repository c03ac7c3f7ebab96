#!/bin/sh
# data_table.sh: `hypoload table FILE [--summary]` on OpenSim files and on malformed input.
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

out=$("$HYPOLOAD" table "$O/01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot" --summary 2>&1)
[ $? -eq 0 ] && ok "IK table exit 0" || bad "IK table exit"
echo "$out" | grep -q '^rows:     151$' && ok "151 rows" || bad "row count"
echo "$out" | grep -q 'knee_angle_r  *rad' && ok "knee in rad" || bad "knee unit"
echo "$out" | grep -q 'angle columns converted from degrees' && ok "degree note" || bad "degree note"

out=$("$HYPOLOAD" table "$O/01_gait10dof18musc_walk/input/subject01_walk_grf.mot" 2>&1)
echo "$out" | grep -q 'events:   ground_force_vy: 2 touchdowns at 0.6182, 1.852' && ok "GRF events listed" || bad "GRF events: $out"

out=$("$HYPOLOAD" table "$O/03_joint_reaction_gait2392/input/subject01_walk1_grf.mot" 2>&1)
echo "$out" | grep -q 'SIMM-style' && ok "SIMM dialect named" || bad "SIMM dialect"

out=$("$HYPOLOAD" table "$O/01_gait10dof18musc_walk/input/subject01_walk.trc" 2>&1)
echo "$out" | grep -q 'columns:  123' && ok "trc: 41 markers x 3" || bad "trc columns"

out=$("$HYPOLOAD" table "$O/05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot" --pipeline opensim 2>&1)
echo "$out" | grep -q 'pipeline: opensim, cut-off 6 Hz, kinematics; 121 output rows from -2.0000001e-07 s' && ok "opensim pipeline grid" || bad "pipeline: $out"
"$HYPOLOAD" table "$O/05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot" --pipeline bogus >/dev/null 2>&1
[ $? -eq 1 ] && ok "unknown pipeline exit 1" || bad "unknown pipeline"

printf 'T\r\nendheader\r\ntime\ta\r\n0\t1\r\n0.1\t1.2.3\r\n' > "$tmp/bad.mot"
err=$("$HYPOLOAD" table "$tmp/bad.mot" 2>&1)
rc=$?
[ $rc -eq 1 ] && ok "malformed: exit 1" || bad "malformed exit $rc"
echo "$err" | grep -q "bad.mot:5:5: malformed number '1.2.3' in column 'a'" && ok "file:line:col message" || bad "message: $err"

"$HYPOLOAD" table /nonexistent.mot >/dev/null 2>&1; [ $? -eq 1 ] && ok "missing file exit 1" || bad "missing file"
"$HYPOLOAD" table >/dev/null 2>&1; [ $? -eq 1 ] && ok "no file exit 1" || bad "no file"
"$HYPOLOAD" table a b >/dev/null 2>&1; [ $? -eq 1 ] && ok "two files exit 1" || bad "two files"
exit $fail
