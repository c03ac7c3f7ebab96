#!/bin/sh
# scale_study.sh: a subject scaled inside a study (scaled(...), issue 21). The data
# (tests/mocap/gen_static.sh) come from the hopper with markers scaled by known factors (pelvis
# 1.06, femur_r 1.12, tibia_r 0.93): check recovers them from the static trial and solves the
# hop's IK with the scaled, marker-placed model; bad input is an error at its study line; run
# makes the scaled model once (a cached stage, reused by a rerun, made again when the static trial
# changes), solves each marker trial's IK once for all its guesses, tracks the hop with the scaled
# model (10 intervals, no muscles: ~25 s CPU under ASan) and reports the scaling; oracle case 09's
# ScaleTool setup through a study gives `hypoload scale`'s model byte for byte (skipped without
# the oracle).
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
S=tests/mocap
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cp $S/* "$T/"
E=--executor=echo

# check: the factors, the static pose's and the hop's marker errors
out=$("$HYPOLOAD" check $S/hop_scaled.study 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "^subject S01 (tests/mocap/hop_scaled.study:11:11): .*hopper2d_markers.osim scaled to 70 kg" &&
  echo "$out" | grep -q "^  pelvis  *1.060000 1.060000 1.060000" && echo "$out" | grep -q "^  femur_r  *1.120000 1.120000 1.120000" &&
  echo "$out" | grep -q "^  tibia_r  *0.930000 0.930000 0.930000" && echo "$out" | grep -q "^  torso  *1.000000 1.000000 1.000000" &&
  echo "$out" | grep -q "measurement thigh  *factor 1.120000  (1 pair, 20 frames)" &&
  echo "$out" | grep -q "static pose (12 markers): marker error RMS 0.00 mm, max 0.00 mm" &&
  echo "$out" | grep -q "hopS01_1g_01: .*IK of 95 frames (12 markers): marker error RMS 0.00 mm, max 0.00 mm" &&
  ok "check: the known factors recovered, the hop's IK with the scaled model exact" || bad "check: $rc $out"

# bad input: an error at the study's line, exit 1
err() { # WHAT PATTERN [check options]: check of $T/b.study
  what=$1; pat=$2; shift 2
  out=$("$HYPOLOAD" check "$@" "$T/b.study" 2>&1); rc=$?
  [ $rc -eq 1 ] && echo "$out" | grep -q -- "$pat" && ok "$what" || bad "$what: $rc $out"
}
sed 's|static = "static_S01.trc"|static = "nothere.trc"|' $S/hop_scaled.study >"$T/b.study"
err "--strict: a missing static trial is an error at its argument" "b.study:11:49: error: scaled: the static trial file '.*nothere.trc' does not exist" --strict
out=$("$HYPOLOAD" check "$T/b.study" 2>&1)
echo "$out" | grep -q "S01: not scaled, note: .*b.study:11:49: file missing: .*nothere.trc" &&
  ok "a missing static trial is a note without --strict" || bad "missing static note: $out"
sed 's|knee_r\t|knee_x\t|' $S/static_S01.trc >"$T/static_S01.trc"
cp $S/hop_scaled.study "$T/b.study"
err "a measurement marker absent from the static trial: at the measurement" \
  "b.study:14:29: error: subject 'S01': marker 'knee_r' is not in the static trial .*static_S01.trc"
cp $S/static_S01.trc "$T/"
sed 's|"thigh_r", "knee_r"|"thigh_r", "knee_q"|' $S/hop_scaled.study >"$T/b.study"
err "a measurement marker absent from the model" "b.study:14:29: error: subject 'S01': marker 'knee_q' is not on the model"
sed 's|"thigh_r", "knee_r"|"knee_r", "knee_r"|' $S/hop_scaled.study >"$T/b.study"
err "coinciding markers: at the pair" "b.study:14:37: error: measure: the markers of a pair coincide ('knee_r' twice)"
sed 's|bodies = \["femur_r"\]|bodies = ["femur_x"]|' $S/hop_scaled.study >"$T/b.study"
err "a body the model lacks: at the measurement" "b.study:14:29: error: subject 'S01': measurement 'thigh': body 'femur_x' is not in the model"
sed 's|static = "static_S01.trc",|static = "static_S01.trc", factors = {torso = 1.1, humerus = [1, 2, 1]},|' $S/hop_scaled.study >"$T/b.study"
err "a factor's body the model lacks: at the factor" "b.study:11:110: error: subject 'S01': unknown body 'humerus' in the ScaleSet"
sed 's|static = "static_S01.trc",|static = "static_S01.trc", time = [0, 0.1],|' $S/hop_scaled.study >"$T/b.study"
err "a time range without units" "b.study:11:76: error: scaled: 'time' must be \[start, end\] in s"
sed 's|static = "static_S01.trc",||' $S/hop_scaled.study >"$T/b.study"
err "measurements without a static trial" "b.study:11:11: error: scaled: measurements need the static trial"
sed 's|factor|x|; s|^subject S01 {|model gen { source = scaled(osim("hopper2d_markers.osim"), factors = {torso = 1.1}) }\nsubject S01 {|' \
  $S/hop_scaled.study >"$T/b.study"
err "scaled(...) as a model block's source" "error: 'source' must be osim(\"file.osim\") or bundled(\"name\"): a scaled(...) model belongs to one subject"

# run (echo executor: no solve): the stage, reused, made again when the static trial changes
"$HYPOLOAD" run "$T/hop_scaled.study" --out "$T/e" $E --plain >"$T/l1" 2>&1
"$HYPOLOAD" run "$T/hop_scaled.study" --out "$T/e" $E --plain >"$T/l2" 2>&1
sed -i '7s/12\.7970/12.7971/' "$T/static_S01.trc"
"$HYPOLOAD" run "$T/hop_scaled.study" --out "$T/e" $E --plain >"$T/l3" 2>&1
grep -q "^scaling S01 (" "$T/l1" && grep -q "(0 from the cache)" "$T/l1" &&
  grep -q "^scaling S01: cached" "$T/l2" && grep -q "(1 from the cache)" "$T/l2" &&
  grep -q "^scaling S01 (" "$T/l3" && grep -q "(0 from the cache)" "$T/l3" &&
  [ "$(ls -d "$T"/e/stages/scale-* | wc -l)" -eq 2 ] && [ -f "$T/e/scaled/S01/scaled_model.osim" ] &&
  [ -f "$T/e/scaled/S01/scale_factors.xml" ] && grep -q "<segment>femur_r</segment>" "$T/e/scaled/S01/scale_factors.xml" &&
  ok "run: the scaled model a cached stage; a changed static trial scales again and solves again" ||
  bad "run stages: $(cat "$T/l1" "$T/l2" "$T/l3")"
cp $S/static_S01.trc "$T/"
# two guesses: one IK for both
sed 's|guesses = \["data_informed"\]|guesses = ["data_informed", "zero"]|' $S/hop_scaled.study >"$T/g2.study"
"$HYPOLOAD" run "$T/g2.study" --out "$T/e2" $E --plain >"$T/l4" 2>&1
[ "$(grep -c "^inverse kinematics S01 hopS01_1g_01: 95 frames, 12 markers" "$T/l4")" -eq 1 ] &&
  [ "$(ls -d "$T"/e2/stages/ik-* | wc -l)" -eq 1 ] && grep -q "^2 jobs" "$T/l4" &&
  ok "run: one IK stage for the trial's two guesses" || bad "IK stage: $(cat "$T/l4")"

# run: scaling, IK and tracking with the scaled model; the report's scaling table
if "$HYPOLOAD" run $S/hop_scaled.study --out "$T/out" -j 1 --plain >"$T/log" 2>&1; then
  d=$(ls -d "$T"/out/cache/*/ | head -n 1)
  st=$(ls -d "$T"/out/stages/ik-*)
  cmp -s "$d/ik.mot" "$st/ik.mot" && ok "run: the job's ik.mot is the IK stage's" || bad "ik.mot: $(ls "$d" "$st")"
  python3 - "$T/out/results.json" <<'PY' && ok "results.json: converged, the marker errors" || bad "results.json"
import json, sys
j = json.load(open(sys.argv[1]))['jobs'][0]
me = j['marker_errors']
assert j['status'] == 'converged', j['status']
assert me['frames'] == 95 and me['markers'] == 12 and 0 <= me['rms'] < 1e-5, me
PY
  grep -q "| S01 | .*hopper2d_markers.osim | 79.9 -> 70 kg | pelvis 1.06, femur_r 1.12, tibia_r 0.93 | RMS 0.00 mm, max 0.00 mm" "$T/out/report/scaling.md" &&
    grep -q "Scaling" "$T/out/report/report.html" &&
    ok "the report: the scaling table" || bad "report scaling: $(cat "$T/out/report/scaling.md" 2>&1)"
else
  bad "run: $(cat "$T/log")"
fi

# the committed files are what the generator writes
mkdir -p "$T/g/tests/mocap" "$T/g/studies/hopping_hypogravity/data" &&
  cp $S/gen_static.sh $S/trc_markers.py $S/hopper2d_markers.osim "$T/g/tests/mocap/" &&
  cp studies/hopping_hypogravity/data/hop_1g_01.mot "$T/g/studies/hopping_hypogravity/data/" &&
  H=$(cd "$(dirname "$HYPOLOAD")" && pwd)/$(basename "$HYPOLOAD") && (cd "$T/g" && sh tests/mocap/gen_static.sh "$H" >/dev/null) &&
  cmp -s "$T/g/tests/mocap/static_S01.trc" $S/static_S01.trc && cmp -s "$T/g/tests/mocap/hopS01_1g_01.trc" $S/hopS01_1g_01.trc &&
  ok "tests/mocap static_S01.trc, hopS01_1g_01.trc = gen_static.sh output" || bad "tests/mocap differs from gen_static.sh"

# oracle case 09: OpenSim's Scale setup through a study = hypoload scale --setup
O=${HYPOLOAD_ORACLE:-../shared/oracle}/09_gait2354_scale_ik
if [ -d "$O" ]; then
  O=$(cd "$O" && pwd)
  mkdir -p "$T/c09"
  cp "$O/setup/subject01_Setup_Scale.xml" "$O/model/gait2354_simbody.osim" "$O/input/gait2354_Scale_MarkerSet.xml" \
     "$O/input/subject01_static.trc" "$T/c09/"
  "$HYPOLOAD" scale --setup "$T/c09/subject01_Setup_Scale.xml" >/dev/null 2>&1
  printf 'subject subject01 {\n  mass = 72.6 kg\n  model = scaled(osim("%s/model/gait2354_simbody.osim"), setup = "%s/setup/subject01_Setup_Scale.xml",\n    static = "%s/input/subject01_static.trc", markers = "%s/input/gait2354_Scale_MarkerSet.xml")\n}\ncondition "walk" {\n  gravity = 1 g0\n  trials = motion_capture("%s/input/subject01_walk1.trc", ik = "%s/setup/subject01_Setup_IK.xml")\n}\n' \
    "$O" "$O" "$O" "$O" "$O" "$O" >"$T/c09.study"
  out=$("$HYPOLOAD" check "$T/c09.study" 2>&1); rc=$?
  "$HYPOLOAD" run "$T/c09.study" --out "$T/c09out" $E --plain >"$T/l9" 2>&1
  [ $rc -eq 0 ] && echo "$out" | grep -q "^  pelvis  *1.024577 1.024577 1.024577" &&
    echo "$out" | grep -q "IK of 73 frames (31 markers)" &&
    cmp -s "$T/c09out/scaled/subject01/scaled_model.osim" "$T/c09/subject01_simbody.osim" &&
    cmp -s "$T/c09out/scaled/subject01/static_pose.mot" "$T/c09/subject01_static_output.mot" &&
    cmp -s "$T/c09out/scaled/subject01/scale_factors.xml" "$T/c09/subject01_scaleSet_applied.xml" &&
    ok "case 09 through a study: hypoload scale's model, pose and factors byte for byte" || bad "case 09: $rc $out $(cat "$T/l9")"
else
  echo "SKIP: case 09 (the OpenSim oracle data are absent: $O)"
  [ $fail -eq 0 ] && exit 77
fi
exit $fail
