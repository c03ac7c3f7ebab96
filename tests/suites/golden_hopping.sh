#!/bin/sh
# golden_hopping.sh: golden outputs of the synthetic participant. `hypoload synth` solves the
# reduced study tests/golden/hopping_reduced.study (one hop at 0.17 g and one at 1 g, 25 ms mesh,
# 300 surrogate poses) and tests/golden/golden_hopping.py compares contact times, frequencies,
# GRF peaks and impulses, quadriceps / triceps surae peak forces, knee JRF and knee flexion peaks
# and the lab files' shapes with tests/golden/hopping_expected.csv within the tolerances stated
# there (numbers, not bytes). Regenerate the expected values (after a deliberate change):
#   build/rel/hypoload synth tests/golden/hopping_reduced.study --out /tmp/g &&
#   python3 tests/golden/golden_hopping.py /tmp/g tests/golden/hopping_expected.csv --write
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! "$HYPOLOAD" synth tests/golden/hopping_reduced.study --out "$tmp/out" >"$tmp/log" 2>&1; then
  echo "FAIL: hypoload synth tests/golden/hopping_reduced.study:"; cat "$tmp/log"; exit 1
fi
cat "$tmp/log"
python3 tests/golden/golden_hopping.py "$tmp/out" tests/golden/hopping_expected.csv || exit 1
# bad input: a condition without hops is a user error naming the file and line
printf 'subject P { mass = 80 kg\n model = bundled("hopper2d") }\nproblem p { mesh = 10\n cost.e = 1 }\ncondition "c" { gravity = 1 g0 }\n' >"$tmp/bad.study"
"$HYPOLOAD" synth "$tmp/bad.study" --out "$tmp/bad" >"$tmp/o" 2>"$tmp/e"
rc=$?
if [ $rc -eq 1 ] && grep -q "bad.study:5:.*hops" "$tmp/e"; then echo "ok: condition without hops: exit 1 with file:line"
else echo "FAIL: condition without hops: exit $rc"; cat "$tmp/e"; exit 1; fi
# inconsistent options of the periodic problem: user errors naming the file and line
sed 's/^  record.cycles = 1/  template.cycles = 1/' tests/golden/hopping_reduced.study >"$tmp/per1.study"
sed 's/^  flight_margin = 1/  flight_margin = -1/' tests/golden/hopping_reduced.study >"$tmp/per2.study"
sed 's/^  periodic = true/  periodic = 1/' tests/golden/hopping_reduced.study >"$tmp/per3.study"
sed 's/^  periodic = true/  periodic = true\n  lab_inverse_dynamics = 1/' tests/golden/hopping_reduced.study >"$tmp/per4.study"
sed 's/^  periodic = true/  periodic = true\n  lift = true/' tests/golden/hopping_reduced.study >"$tmp/per5.study"
for k in 1 2 3 4 5; do
  "$HYPOLOAD" synth "$tmp/per$k.study" --out "$tmp/bad$k" >"$tmp/o" 2>"$tmp/e"
  rc=$?
  case $k in 1) want="per1.study:[0-9]*:[0-9]*: error: problem 'synthetic_hop': 'template.cycles' is not used by the periodic problem";;
             2) want="per2.study:[0-9]*:[0-9]*: error: problem 'synthetic_hop': 'flight_margin' must be a whole number of mesh intervals >= 0";;
             3) want="per3.study:[0-9]*:[0-9]*: error: .*'periodic' must be true or false";;
             4) want="per4.study:18:26: error: problem 'synthetic_hop': 'lab_inverse_dynamics' must be true or false";;
             5) want="per5.study:[0-9]*:[0-9]*: error: problem 'synthetic_hop': 'lift' is used only by a 3-D model with two legs";; esac
  # per4: the line quoted (4 spaces in front) and the caret under its column 26
  caret=1
  [ $k -eq 4 ] && { grep -q "^      lab_inverse_dynamics = 1\$" "$tmp/e" && grep -q "^                             ^\$" "$tmp/e" || caret=0; }
  if [ $rc -eq 1 ] && grep -q "$want" "$tmp/e" && [ $caret -eq 1 ]; then echo "ok: periodic with an inconsistent option ($k): exit 1 with file:line"
  else echo "FAIL: periodic with an inconsistent option ($k): exit $rc"; cat "$tmp/e"; exit 1; fi
done
# a condition at 0 g0 (microgravity) or at a gravity other than the model's: a clear error, no nan
for g in "0 g0" "0.17 g0"; do
  sed "/^condition \"1 g\"/,/^}/s/gravity = 1 g0/gravity = $g/" tests/golden/hopping_reduced.study >"$tmp/g.study"
  "$HYPOLOAD" synth "$tmp/g.study" --out "$tmp/bad_g" >"$tmp/o" 2>"$tmp/e"
  rc=$?
  if [ $rc -eq 1 ] && grep -q "g.study:[0-9]*:[0-9]*: error: condition '1 g': gravity [0-9.]* m/s^2.*support force under the model's gravity" "$tmp/e" &&
     ! grep -qi "nan" "$tmp/e" "$tmp/o" && { [ "$g" != "0 g0" ] || grep -q "microgravity" "$tmp/e"; }; then
    echo "ok: condition gravity = $g: exit 1, says how synth emulates a level"
  else echo "FAIL: condition gravity = $g: exit $rc"; cat "$tmp/o" "$tmp/e"; exit 1; fi
done
"$HYPOLOAD" synth >"$tmp/o" 2>"$tmp/e"
[ $? -eq 1 ] && echo "ok: no arguments: usage, exit 1" || { echo "FAIL: no arguments"; exit 1; }
