#!/bin/sh
# adapt_study.sh: `hypoload adapt --study S` takes its parameters from the study's adaptation
# block (issue 8): the stdlib block reproduces the paper defaults, changed fields change the
# prescription, and unknown, ill-typed or incomplete fields are errors naming the study line.
set -u
fail=0
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
ROOT=$(pwd)

# the reference hop of FORMULATION 8.6: 0.7 sin(pi t / 0.3 s) over a 0.5 s cycle
awk 'BEGIN { pi = atan2(0, -1); print "hop\nversion=1\nnRows=501\nnColumns=2\ninDegrees=no\nendheader\ntime\tq";
  for (i = 0; i <= 500; i++) { t = i * 0.001; f = (t <= 0.3) ? 0.7 * sin(pi * t / 0.3) : 0;
    printf "%.6f\t%.10f\n", t, f } }' > "$T/hop.sto"
reps() { sed -n 's/^repetitions  *\([0-9.]*\) .*/\1/p'; }

# 1. the stdlib block gives what the C defaults give (the calibration included)
a=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q 2>&1 | reps)
b=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$ROOT/stdlib/adaptation/wisdom2015.study" 2>&1 | reps)
[ -n "$a" ] && [ "$a" = "$b" ] && ok "stdlib wisdom2015 block = C defaults ($a reps)" || bad "stdlib block: '$a' vs '$b'"

# 2. a study extending it: prescription fields are taken from the block
cat > "$T/mission.study" <<'S'
import "stdlib/adaptation/wisdom2015" as w
adaptation moon extends w.wisdom2015 {
  sessions_per_week = 2
  weeks = 2
  target = 5 %
  set_rest = 90 s
}
S
out=$(HYPOLOAD_STDLIB="$ROOT/stdlib" "$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$T/mission.study" 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "adaptation 'moon'" && echo "$out" | grep -q "to +5 % CSA" &&
  echo "$out" | grep -q "2 sessions a week for 2 weeks" && ok "fields of an extending block" || bad "extending block: $rc $out"

# 3. a block without calibration uses its tau and delta: delta = 0 is linear growth,
#    N = target tau / S with S = 0.0791849575 s (FORMULATION 8.6): 0.0337 * 200 / S = 85.117
cat > "$T/linear.study" <<'S'
adaptation linear {
  muscles = ["q"]
  tau = 200 s
  delta = 0
  baseline_csa = 100 cm^2
}
S
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$T/linear.study" 2>&1); rc=$?
n=$(echo "$out" | reps)
[ $rc -eq 0 ] && ! echo "$out" | grep -q "^calibration" &&
  awk -v n="$n" 'BEGIN { exit !(n > 85.10 && n < 85.13) }' &&
  echo "$out" | grep -q "(3.37 cm^2)" && ok "uncalibrated block: $n reps (analytic 85.117), cm^2 converted" ||
  bad "uncalibrated block: $rc $out"

# 4. errors name the study line
err_case() { # name, study text, expected message part
  printf '%s\n' "$2" > "$T/e.study"
  out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$T/e.study" 2>&1); rc=$?
  [ $rc -eq 1 ] && echo "$out" | grep -q -- "$3" && ok "$1" || bad "$1: $rc $out"
}
err_case "unknown field" 'adaptation a {
  muscles = ["q"]
  repz_per_set = 12
}' "e.study:3:[0-9]*: error: adaptation 'a': unknown field 'repz_per_set'"
err_case "wrong dimension" 'adaptation a {
  muscles = ["q"]
  tau = 3 m
}' "e.study:3:[0-9]*: error: adaptation 'a': 'tau' must be a time"
err_case "rate needs 1/time" 'adaptation a {
  muscles = ["q"]
  disuse_rate = 0.1
}' "e.study:3:[0-9]*: error: adaptation 'a': 'disuse_rate' must be a rate"
err_case "fact missing its gain" 'adaptation a {
  muscles = ["q"]
  calibration.facts = [{sessions = 2}]
}' "e.study:3:[0-9]*: error: adaptation 'a': 'calibration.facts' item 0 is missing 'gain'"
err_case "unknown calibration field" 'adaptation a {
  muscles = ["q"]
  calibration.stimulous = "anchored"
}' "e.study:3:[0-9]*: error: adaptation 'a': unknown field 'calibration.stimulous'"
err_case "out of range" 'adaptation a {
  muscles = ["q"]
  max_size = 0.5
}' "e.study:1:[0-9]*: error: adaptation 'a':"
err_case "unknown law" 'adaptation a {
  muscles = ["q"]
  model = "hill"
}' "unknown adaptation model 'hill'"
err_case "two blocks need --adaptation" 'adaptation a {
  muscles = ["q"]
}
adaptation b {
  muscles = ["q"]
}' "choose one with --adaptation NAME"
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$T/e.study" --adaptation b --tau 300 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "adaptation 'b'" && ok "--adaptation picks a block" || bad "--adaptation: $rc $out"
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$T/e.study" --adaptation c 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "no adaptation block named 'c'" && ok "unknown block name" || bad "block c: $rc $out"
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column q --study "$T/missing.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "missing.study" && ok "missing study file" || bad "missing study: $rc $out"
exit $fail
