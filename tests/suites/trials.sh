#!/bin/sh
# trials.sh: `hypoload check` loads a study's trials through the data pipeline (issue 7):
# per-trial summaries, missing files as notes (errors with --strict), and a trial without
# detectable events as an error naming the study line. Data: tests/trials/ (gen_trials.sh).
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
S=tests/trials

out=$("$HYPOLOAD" check $S/hops.study 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "trials data (3 loaded, 1 missing, 0 failed" && ok "three trials loaded, one missing" ||
  bad "hops.study: $rc $out"
# summaries: the generator's hop frequencies (1.6, 1.5, 2.2 Hz) and contacts (0.40, 0.42, 0.25 s)
line() { echo "$out" | grep "^  \[$1\] $2: "; }
freq() { line "$1" "$2" | sed -n 's/.*(\([0-9.]*\) Hz).*/\1/p'; }
contact() { line "$1" "$2" | sed -n 's/.*contact \([0-9.]*\) s.*/\1/p'; }
near() { awk -v x="$1" -v y="$2" -v tol="$3" 'BEGIN { d = x - y; if (d < 0) d = -d; exit !(x != "" && d <= tol) }'; }
near "$(freq moon hop_moon_01)" 1.6 0.05 && near "$(freq moon hop_moon_02)" 1.5 0.05 &&
  near "$(freq earth hop_earth_01)" 2.2 0.05 && ok "hop frequencies 1.6, 1.5, 2.2 Hz" || bad "frequencies: $out"
near "$(contact moon hop_moon_01)" 0.40 0.03 && near "$(contact earth hop_earth_01)" 0.25 0.03 &&
  ok "contact times 0.40, 0.25 s" || bad "contact times: $out"
line moon hop_moon_01 | grep -q "2 touchdowns, 1 take-offs" && line earth hop_earth_01 | grep -q "3 touchdowns, 2 take-offs" &&
  line moon hop_moon_01 | grep -q "support from bwss_force_vy" && ok "events and the BWSS column" || bad "events: $out"
echo "$out" | grep -q "^  \[mars\] hop_mars_\*: not loaded, note: .*hops.study:22:[0-9]*: file missing: trial 'hop_mars_\*' (condition 'mars'): no motion file matches" &&
  ok "missing files are a note naming the study line" || bad "missing note: $out"

out=$("$HYPOLOAD" check --strict $S/hops.study 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "hops.study:22:[0-9]*: error: .*no files match" && ok "--strict: missing files are errors" ||
  bad "strict: $rc $out"

out=$("$HYPOLOAD" check $S/flat.study 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "flat.study:8:[0-9]*: error: condition 'still': .*flat_01.*no touchdown found" &&
  ok "a trial without events is an error naming the study line" || bad "flat: $rc $out"

out=$("$HYPOLOAD" check --json $S/hops.study 2>/dev/null); rc=$?
[ $rc -eq 0 ] && ! echo "$out" | grep -q "trials data" && ok "--json output is the plan only" || bad "json: $rc"

T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# a condition's `pipeline` field chooses the pipeline; an unknown name is an error at the trial
pipe_study() {
  printf 'condition "c" {\n  gravity = 1 g0\n  pipeline = "%s"\n  trials = motion_files("%s/data/hop_earth_*.mot", grf = "%s/data/hop_earth_*_grf.mot",\n    crop = touchdown_to_touchdown(before = 0.15 s))\n}\n' \
    "$1" "$(pwd)/$S" "$(pwd)/$S" > "$T/p.study"
}
pipe_study opensim
out=$("$HYPOLOAD" check "$T/p.study" 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "(1 loaded, 0 missing, 0 failed" && ok "pipeline = \"opensim\"" || bad "opensim: $rc $out"
pipe_study butterworth
out=$("$HYPOLOAD" check "$T/p.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "p.study:4:[0-9]*: error: trial 'hop_earth_01' (condition 'c'): unknown pipeline butterworth" &&
  ok "unknown pipeline name" || bad "unknown pipeline: $rc $out"

# the committed files are what the generator writes
mkdir -p "$T/tests/trials" && cp $S/gen_trials.sh "$T/tests/trials/" && (cd "$T" && sh tests/trials/gen_trials.sh) &&
  diff -r "$T/tests/trials/data" $S/data >/dev/null && ok "data = gen_trials.sh output" || bad "data differ from the generator"
exit $fail
