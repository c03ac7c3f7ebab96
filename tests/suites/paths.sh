#!/bin/sh
# paths.sh: `hypoload paths` end to end on oracle case 04 (lengths file layout, moment-arm file,
# error messages naming the file and the problem).
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
C=$O/04_rajagopal2015_run_muscle_geometry
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$HYPOLOAD" paths $C/model/subject01_RRA_Adjusted.osim --coordinates $C/input/cmc_Kinematics_q.sto \
  -o "$out/run.sto" --moment-arms knee_angle_r >"$out/log" 2>&1
rc=$?
if [ $rc -ne 0 ]; then echo "FAIL: paths exit $rc"; cat "$out/log"; fail=1; else echo "ok: paths runs"; fi
head -1 "$out/run.sto" | grep -q '^Length$' || { echo "FAIL: title line"; fail=1; }
grep -q '^nRows=47$' "$out/run.sto" || { echo "FAIL: 47 rows"; fail=1; }
grep -q '^time	addbrev_r	addlong_r' "$out/run.sto" || { echo "FAIL: muscle columns"; fail=1; }
[ -s "$out/run_MomentArm_knee_angle_r.sto" ] || { echo "FAIL: moment-arm file"; fail=1; }
# --path-forces: OpenSim's kind of moment arm; the same as -dl/dq for a straight-line muscle
"$HYPOLOAD" paths $C/model/subject01_RRA_Adjusted.osim --coordinates $C/input/cmc_Kinematics_q.sto \
  -o "$out/pf.sto" --moment-arms knee_angle_r --path-forces >"$out/log" 2>&1 || { echo "FAIL: --path-forces"; cat "$out/log"; fail=1; }
paste "$out/run_MomentArm_knee_angle_r.sto" "$out/pf_MomentArm_knee_angle_r.sto" | awk -F'\t' -v n=0 '
  $1 == "time" { for (i = 1; i <= NF; i++) if ($i == "recfem_r") { if (!a) a = i; else b = i } next }
  a && b && $1 + 0 == $1 { d = $a - $b; if (d < 0) d = -d; if (d > 1e-7) bad = 1; n++ }
  END { if (bad || n == 0) { print "FAIL: recfem_r path-force arm"; exit 1 } }' || fail=1
# WrapTorus is not supported: the arm26 model with its ellipsoids renamed to tori
sed 's/WrapEllipsoid/WrapTorus/g' $O/05_arm26_elbow_flex/model/arm26.osim >"$out/torus.osim"
"$HYPOLOAD" paths "$out/torus.osim" --coordinates $C/input/cmc_Kinematics_q.sto \
  -o "$out/a.sto" >"$out/err" 2>&1
rc=$?
[ $rc -eq 1 ] || { echo "FAIL: unsupported wrap exit $rc"; fail=1; }
grep -q "torus.osim:[0-9]*: muscle 'TRIlong' wraps over WrapTorus 'TRIlonghh'" "$out/err" || { echo "FAIL: wrap message"; cat "$out/err"; fail=1; }
"$HYPOLOAD" paths $C/model/subject01_RRA_Adjusted.osim >/dev/null 2>&1
[ $? -eq 1 ] || { echo "FAIL: missing --coordinates"; fail=1; }
# surrogates: report, cache written then reused
"$HYPOLOAD" paths $O/05_arm26_elbow_flex/model/arm26.osim --skip-unsupported-wraps \
  --fit r_shoulder_elev,r_elbow_flex --samples 300 --report "$out/fit.md" --cache "$out/fit.txt" >"$out/log" 2>&1
[ $? -eq 0 ] || { echo "FAIL: --fit"; cat "$out/log"; fail=1; }
grep -q '^| BRA | r_elbow_flex | 3 |' "$out/fit.md" || { echo "FAIL: fit report"; cat "$out/fit.md"; fail=1; }
"$HYPOLOAD" paths $O/05_arm26_elbow_flex/model/arm26.osim --skip-unsupported-wraps \
  --fit r_shoulder_elev,r_elbow_flex --samples 300 --report "$out/fit2.md" --cache "$out/fit.txt" >/dev/null 2>&1
grep -q 'from the cache' "$out/fit2.md" || { echo "FAIL: cache not used"; fail=1; }
"$HYPOLOAD" paths $O/05_arm26_elbow_flex/model/arm26.osim --skip-unsupported-wraps --fit nope >"$out/err" 2>&1
grep -q "'nope' is not a coordinate" "$out/err" || { echo "FAIL: --fit bad coordinate"; cat "$out/err"; fail=1; }
[ $fail -eq 0 ] && echo "ok: all"
exit $fail
