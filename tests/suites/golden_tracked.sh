#!/bin/sh
# golden_tracked.sh: golden outputs of the tracked default study. `hypoload run` solves the
# reduced study tests/golden/hopping_tracked.study (studies/hopping_hypogravity.study with hop 01
# of each of the five gravity levels, a 20-interval mesh, the data-informed guess only, 300
# surrogate poses) and writes results.json and the report; tests/golden/golden_tracked.py
# compares per condition the job status, GRF, NJM and JRF peaks and impulses (hip, knee, ankle),
# quadriceps peak forces, the prescription and knee curve values with
# tests/golden/tracked_expected.csv within the tolerances stated (and justified) there.
# Regenerate the expected values (after a deliberate change, or new data in
# studies/hopping_hypogravity/data/) with the release binary:
#   make -j2 build/rel/hypoload &&
#   build/rel/hypoload run tests/golden/hopping_tracked.study --out /tmp/gt -j 2 &&
#   python3 tests/golden/golden_tracked.py /tmp/gt tests/golden/tracked_expected.csv --write
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! "$HYPOLOAD" run tests/golden/hopping_tracked.study --out "$tmp/out" -j 2 --quiet >"$tmp/log" 2>&1; then
  echo "FAIL: hypoload run tests/golden/hopping_tracked.study:"; cat "$tmp/log"
  for f in "$tmp"/out/cache/*/ipopt.txt; do [ -f "$f" ] && { echo "== $f"; tail -25 "$f"; }; done
  exit 1
fi
cat "$tmp/log"
python3 tests/golden/golden_tracked.py "$tmp/out" tests/golden/tracked_expected.csv || exit 1
# the comparison can fail: one expected GRF peak 30 % off must be reported as a miss
awk -F, 'BEGIN { OFS = "," } $2 == "grf.peak" && !done { $3 = $3 * 1.3; done = 1 } { print }' \
  tests/golden/tracked_expected.csv >"$tmp/off.csv"
if python3 tests/golden/golden_tracked.py "$tmp/out" "$tmp/off.csv" >"$tmp/o" 2>&1; then
  echo "FAIL: a GRF peak 30 % off the expected value passed"; exit 1
elif grep -q "^FAIL: .* grf.peak" "$tmp/o"; then echo "ok: a GRF peak 30 % off is a miss"
else echo "FAIL: perturbed expected file: no grf.peak miss reported"; cat "$tmp/o"; exit 1; fi
# bad input: a trial whose motion file does not exist is a user error naming the file and line,
# and nothing is run
mkdir -p "$tmp/bad"
sed -e 's|\.\./\.\./studies/hopping_hypogravity/data/hop_{level}g_01|data/hop_{level}g_99|g' \
  tests/golden/hopping_tracked.study >"$tmp/bad/bad.study"
"$HYPOLOAD" run "$tmp/bad/bad.study" --out "$tmp/bad/out" -j 1 >"$tmp/o" 2>"$tmp/e"
rc=$?
if [ $rc -eq 1 ] && grep -q "bad.study:[0-9]*:[0-9]*: error: motion file .*hop_0.17g_99.mot' does not exist" "$tmp/e" &&
   [ ! -e "$tmp/bad/out/results.json" ]; then
  echo "ok: missing motion file: exit 1 with file:line, nothing run"
else echo "FAIL: missing motion file: exit $rc"; cat "$tmp/e"; exit 1; fi
