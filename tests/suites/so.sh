#!/bin/sh
# so.sh: `hypoload so` on oracle case 05 (arm26, cylinder and ellipsoid wraps, 6 Hz filter):
# non-physiological mode against OpenSim's StaticOptimization — OpenSim's activations must meet
# our constraints within its own solver tolerance and cost no less than ours (ours is the exact
# optimum); file layout; physiological mode runs; bad arguments.
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
C=$O/05_arm26_elbow_flex
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$HYPOLOAD" so $C/model/arm26.osim --coordinates $C/reference/IK/arm26_InverseKinematics.mot --filter 6 \
  --physiology off -o "$out/np.sto" --compare $C/reference/SO/NonphysiologicalResults/arm26_StaticOptimization_activation.sto \
  >"$out/log" 2>&1
rc=$?
if [ $rc -ne 0 ]; then echo "FAIL: so exit $rc"; cat "$out/log"; fail=1; else echo "ok: so runs"; fi
head -1 "$out/np.sto" | grep -q '^Static Optimization$' || { echo "FAIL: title"; fail=1; }
grep -q '^nRows=121$' "$out/np.sto" || { echo "FAIL: 121 rows"; fail=1; }
grep -q '^time	TRIlong	TRIlat	TRImed	BIClong	BICshort	BRA$' "$out/np.sto" || { echo "FAIL: columns"; fail=1; }
[ -s "$out/np_force.sto" ] || { echo "FAIL: force file"; fail=1; }
grep -q "121 frames matched" "$out/log" || { echo "FAIL: frames"; cat "$out/log"; fail=1; }
# OpenSim's solution is feasible for our constraints to its tolerance (its residual <= 5e-4 N m;
# 0.03 N m when the moment arms are taken as -dl/dq instead of from the path forces)
awk '/largest residual/ { for (i = 1; i < NF; i++) if ($i == "residual") r = $(i + 1) + 0; if (r > 5e-4) { print "FAIL: reference residual " r; exit 1 } else print "ok: reference residual " r }' "$out/log" || fail=1
# ... and costs no less than ours: ours/reference <= 1 + 1e-3 at every frame
awk '/ours \/ reference/ { gsub(",", ""); mx = $NF + 0; mean = $(NF-4) + 0;
     if (mx > 1.001 || mean > 1.0) { print "FAIL: cost ratio mean " mean " max " mx; exit 1 } else print "ok: cost ratio mean " mean " max " mx }' "$out/log" || fail=1
# activations within 5e-3 (OpenSim's co-activation at its tolerance) and F = a * F0 in the force file
awk '/ rms / { if ($5 + 0 > 5e-3) { print "FAIL: " $1 " max " $5; bad = 1 } } END { exit bad }' "$out/log" || fail=1
awk 'NR > 7 && $1 + 0 > 0.5 { print; exit }' "$out/np.sto" >"$out/a"
awk 'NR > 7 && $1 + 0 > 0.5 { print; exit }' "$out/np_force.sto" >"$out/f"
paste "$out/a" "$out/f" | awk '{ r = $10 / $3; if (!($3 > 0) || r - 624.3 > 1e-6 || r - 624.3 < -1e-6) { print "FAIL: TRIlat F/a " r; exit 1 } else print "ok: F = a F0" }' || fail=1
# physiological modes run and stay close to OpenSim's physiological result
for ph in thelen degroote; do
  "$HYPOLOAD" so $C/model/arm26.osim --coordinates $C/reference/IK/arm26_InverseKinematics.mot --filter 6 \
    --physiology $ph -o "$out/p.sto" --compare $C/reference/SO/PhysiologicalResults/arm26_StaticOptimization_activation.sto \
    >"$out/plog" 2>&1 || { echo "FAIL: physiology $ph"; cat "$out/plog"; fail=1; }
  awk -v ph=$ph '/ rms / { if ($5 + 0 > 0.1) { print "FAIL: " ph " " $1 " max " $5; bad = 1 } } END { exit bad }' "$out/plog" || fail=1
done
# bad input
"$HYPOLOAD" so $C/model/arm26.osim -o "$out/x.sto" >/dev/null 2>&1; [ $? -eq 1 ] || { echo "FAIL: missing --coordinates"; fail=1; }
"$HYPOLOAD" so $C/model/arm26.osim --coordinates $C/reference/IK/arm26_InverseKinematics.mot --physiology hill -o "$out/x.sto" >"$out/err" 2>&1
[ $? -eq 1 ] && grep -q "degroote, thelen or off" "$out/err" || { echo "FAIL: --physiology check"; fail=1; }
"$HYPOLOAD" so $C/model/arm26.osim --coordinates $C/reference/IK/arm26_InverseKinematics.mot --step 0 -o "$out/x.sto" >/dev/null 2>&1
[ $? -eq 1 ] || { echo "FAIL: --step 0"; fail=1; }
sed 's/WrapEllipsoid/WrapTorus/g' $C/model/arm26.osim >"$out/torus.osim"
"$HYPOLOAD" so "$out/torus.osim" --coordinates $C/reference/IK/arm26_InverseKinematics.mot -o "$out/x.sto" >"$out/err" 2>&1
[ $? -eq 1 ] && grep -q "muscle 'TRIlong' wraps over WrapTorus 'TRIlonghh', which is not supported" "$out/err" || { echo "FAIL: torus message"; cat "$out/err"; fail=1; }
# a tendon slack length longer than the path: a warning naming the muscle, no force from it
sed 's#<tendon_slack_length>       0.14300000 </tendon_slack_length>#<tendon_slack_length> 0.9 </tendon_slack_length>#' \
  $C/model/arm26.osim >"$out/slack.osim"
"$HYPOLOAD" so "$out/slack.osim" --coordinates $C/reference/IK/arm26_InverseKinematics.mot --physiology thelen -o "$out/s.sto" >"$out/err" 2>&1
grep -q "slack.osim:[0-9]*: muscle 'TRIlong': tendon_slack_length 0.9 m is longer than its path" "$out/err" || { echo "FAIL: slack warning"; cat "$out/err"; fail=1; }
awk 'NR > 7 && $2 != 0 { print "FAIL: slack TRIlong active " $2; exit 1 }' "$out/s.sto" || fail=1
[ $fail -eq 0 ] && echo "ok: all"
exit $fail
