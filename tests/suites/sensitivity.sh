#!/bin/sh
# sensitivity.sh: the sensitivity of the loads and of the prescription to the assumptions
# (check.sensitivity; docs/RESULTS.md "Sensitivity to the assumptions"). `hypoload run` solves
# tests/sens/hopping_sens.study (two levels of the golden tracked study, 0.5 g and 1 g, N = 20)
# with every job re-solved, warm-started, at -10 % and +10 % of the muscles' maximal isometric
# force, and the adaptation threshold moved by -50 % and +50 %; tests/sens/check_sens.py checks
# the findings, the band per level against the anchored law's closed form, and the report's
# table, CSV and figure. Then the option's errors (hypoload check: file, line and column).
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! "$HYPOLOAD" run tests/sens/hopping_sens.study --out "$tmp/out" -j 2 --quiet >"$tmp/log" 2>&1; then
  echo "FAIL: hypoload run tests/sens/hopping_sens.study:"; cat "$tmp/log"; exit 1
fi
python3 tests/sens/check_sens.py "$tmp/out" || exit 1
# the checker can fail: a band that leaves the prescription out is reported
python3 - "$tmp/out/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for c in r["conditions"]:
    if c["name"] == "1 g": c["sensitivity"]["reps_low"] = 300
json.dump(r, open(sys.argv[1], "w"))
PY
if python3 tests/sens/check_sens.py "$tmp/out" >"$tmp/o" 2>&1; then echo "FAIL: a band above the prescription passed"; exit 1
elif grep -q "does not contain the prescription" "$tmp/o"; then echo "ok: a band that leaves out the prescription is a miss"
else echo "FAIL: tampered band: no miss reported"; cat "$tmp/o"; exit 1; fi
# bad values: located errors from `hypoload check`, nothing run
mkdir -p "$tmp/bad"
n=0
while IFS='|' read -r value want; do
  n=$((n + 1))
  sed -e "s|check.sensitivity = {max_isometric_force = 10 %, threshold = 50 %}|check.sensitivity = $value|" \
      -e "s|\.\./\.\./studies|$PWD/studies|g" tests/sens/hopping_sens.study >"$tmp/bad/b$n.study"
  "$HYPOLOAD" check "$tmp/bad/b$n.study" >"$tmp/o" 2>"$tmp/e"
  rc=$?
  if [ $rc -ne 0 ] && grep -q "b$n.study:[0-9]*:[0-9]*: error: .*$want" "$tmp/e"; then echo "ok: check.sensitivity = $value: $want"
  else echo "FAIL: check.sensitivity = $value: exit $rc"; cat "$tmp/e"; exit 1; fi
done <<'CASES'
{tendon_stiffness = 20 N}|check.sensitivity.tendon_stiffness must be a relative change such as 20 %
{tendon_stiffness = 10 deg}|check.sensitivity.tendon_stiffness must be a relative change
{threshold = 0 %}|check.sensitivity.threshold must be a relative change in (0, 90 %], got 0 %
{max_isometric_force = 95 %}|got 95 %
{mass = 10 %}|unknown assumption 'mass'
"yes"|check.sensitivity must be true, false or a record
CASES
