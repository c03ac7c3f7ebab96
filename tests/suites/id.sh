#!/bin/sh
# id.sh: `hypoload id` against OpenSim's InverseDynamicsTool outputs (../shared/oracle cases 05
# and 01), and its errors on bad input.
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
t=${TMPDIR:-/tmp}/hl_id_$$
mkdir -p "$t"
cmp_ref() { # description ours ref tol
  if python3 tests/tools/sto_compare.py "$2" "$3" --tol "$4" > "$t/cmp.txt"; then echo "ok: $1 (max |diff| <= $4)"
  else echo "FAIL: $1"; cat "$t/cmp.txt"; fail=1; fi
}
A=$O/05_arm26_elbow_flex
"$HYPOLOAD" id $A/model/arm26.osim --coordinates $A/reference/IK/arm26_InverseKinematics.mot -o "$t/u.sto" || fail=1
cmp_ref "case 05 unfiltered ID" "$t/u.sto" $A/reference/ID/UnfilteredResults/arm26_InverseDynamics.sto 1e-6
"$HYPOLOAD" id $A/model/arm26_v40000.osim --coordinates $A/reference/IK/arm26_InverseKinematics.mot --filter 6 -o "$t/f.sto" || fail=1
cmp_ref "case 05 filtered ID (4.0 model with base body)" "$t/f.sto" $A/reference/ID/FilteredResults/arm26_InverseDynamics.sto 1e-6
G=$O/01_gait10dof18musc_walk
"$HYPOLOAD" id $G/model/subject01.osim --coordinates $G/reference/IK/subject01_walk_IK.mot \
  --loads $G/input/subject01_walk_grf.xml --filter 6 -o "$t/g.sto" || fail=1
cmp_ref "case 01 ID with two GRFs, 6 Hz" "$t/g.sto" $G/reference/ID/subject01_walk_ID.sto 1e-6

expect() { # description pattern command...
  what=$1; shift; pat=$1; shift
  out=$("$@" 2>&1); rc=$?
  if [ $rc -eq 1 ] && echo "$out" | grep -q -- "$pat"; then echo "ok: $what"; else echo "FAIL: $what (exit $rc): $out"; fail=1; fi
}
head -11 $A/reference/IK/arm26_InverseKinematics.mot > "$t/short.mot"
sed -e 's/r_elbow_flex/r_elbow_flexion/' $A/reference/IK/arm26_InverseKinematics.mot > "$t/renamed.mot"
expect "coordinate missing in the motion" "no column for coordinate 'r_elbow_flex'" "$HYPOLOAD" id $A/model/arm26.osim "$t/renamed.mot"
expect "missing motion file" "cannot" "$HYPOLOAD" id $A/model/arm26.osim "$t/none.mot"
awk 'NR==14{print "0.5\t1\t2"; next} {print}' $A/reference/IK/arm26_InverseKinematics.mot > "$t/nonmono.mot"
expect "non-monotonic time" "increas" "$HYPOLOAD" id $A/model/arm26.osim "$t/nonmono.mot"
awk 'NR==16{print "0.05\tnan\t2"; next} {print}' $A/reference/IK/arm26_InverseKinematics.mot > "$t/nan.mot"
expect "NaN row" "nan\|missing value\|NaN" "$HYPOLOAD" id $A/model/arm26.osim "$t/nan.mot"
"$HYPOLOAD" id $A/model/arm26.osim $A/reference/IK/arm26_InverseKinematics.mot --from 0.5 --to 0.6 > "$t/r.sto" 2>/dev/null
grep -q '^nRows=13$' "$t/r.sto" && echo "ok: --from/--to keep 13 rows" || { echo "FAIL: --from/--to"; fail=1; }
expect "empty time range" "no rows inside" "$HYPOLOAD" id $A/model/arm26.osim $A/reference/IK/arm26_InverseKinematics.mot --from 5
expect "bad --filter" "cut-off frequency" "$HYPOLOAD" id $A/model/arm26.osim "$t/short.mot" --filter x
sed -e 's/calcn_l/calcn_x/' $G/input/subject01_walk_grf.xml > "$t/loads.xml"
cp $G/input/subject01_walk_grf.mot "$t/"
expect "load on an unknown body" "calcn_x" "$HYPOLOAD" id $G/model/subject01.osim $G/reference/IK/subject01_walk_IK.mot --loads "$t/loads.xml"
rm -rf "$t"
exit $fail
