#!/bin/sh
# paper_compare.sh: tools/paper_compare.py (a finished study next to Cowburn et al. 2024's
# published values, tools/cowburn2024.py) on the committed synthetic results of the report
# suite (tests/report/synthetic_results.json, five levels): Table 1's rows carry the run's value,
# the paper's and the difference; the five trends pass on it; each trend fails when the results
# are changed to break it (and --check then exits 1); bad files exit 2 naming the file.
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
SYN=tests/report/synthetic_results.json
P="python3 tools/paper_compare.py"

if $P $SYN --check >"$T/out" 2>&1; then ok "all five trends hold on the synthetic results (--check exit 0)"
else bad "synthetic results: exit $?"; cat "$T/out"; fi
# the 0.17 g row: our 0.98 +- 0.06 BW (make_synthetic.py), the paper's 0.67 +- 0.06, +47 %
grep -q "^| 0.17g | 3 | 0.98 ± 0.06 | 0.67 ± 0.06 | +47 % |" "$T/out" && ok "Table 1 row: ours, paper's, difference" || bad "Table 1 row for 0.17g"
grep -q "^| 1g | 250 ± 25 | 252 ± 14 | -1 % | 7 | 7 |" "$T/out" && ok "prescription row: repetitions and sets next to the paper's" || bad "prescription row for 1g"
grep -q "^| 0.5g | knee | .* | 5.07 ± 0.37 |" "$T/out" && ok "Table 2 knee row carries the paper's JRF peak" || bad "Table 2 row for 0.5g knee"
for n in grf_rising knee_rising ankle_rising knee_ankle reps_falling; do
  grep -q "^- PASS $n:" "$T/out" || bad "trend $n not PASS on the synthetic results"
done

# break each trend in turn: it must be a FAIL line and --check must exit 1
python3 - "$SYN" "$T" <<'PY'
import copy, json, sys
base = json.load(open(sys.argv[1]))
def cond(r, name):
    return next(c for c in r["conditions"] if c["name"] == name)
def joint(c, j):
    return next(x for x in c["joints"] if x["joint"] == j)
cases = {
    "grf_rising": lambda r: cond(r, "0.5g")["grf"]["peak"].update(mean=3.0),
    "knee_rising": lambda r: joint(cond(r, "0.25g"), "knee")["jrf_peak"].update(mean=1.0),
    "ankle_rising": lambda r: joint(cond(r, "1g"), "ankle")["jrf_peak"].update(mean=1.0),
    "knee_ankle": lambda r: joint(cond(r, "0.37g"), "knee")["jrf_peak"].update(mean=12.0),
    "reps_falling": lambda r: cond(r, "0.25g")["prescription"].update(reps_mean="Infinity"),
}
for name, f in cases.items():
    r = copy.deepcopy(base)
    f(r)
    json.dump(r, open("%s/%s.json" % (sys.argv[2], name), "w"))
PY
for n in grf_rising knee_rising ankle_rising knee_ankle reps_falling; do
  $P "$T/$n.json" --check >"$T/o" 2>&1; rc=$?
  if [ $rc = 1 ] && grep -q "^- FAIL $n:" "$T/o"; then ok "broken $n: FAIL line, --check exit 1"
  else bad "broken $n: exit $rc"; cat "$T/o"; fi
done
grep -q "no finite number at 0.25g" "$T/o" && ok "reps_falling names the level without a finite number" || bad "reps_falling reason"

# bad input: exit 2 naming the file
echo '{"format": "something-else"}' >"$T/bad.json"
$P "$T/bad.json" >"$T/o" 2>&1; rc=$?
[ $rc = 2 ] && grep -q "bad.json: not a hypoload results.json" "$T/o" && ok "not a results.json: exit 2 naming it" || { bad "bad.json: exit $rc"; cat "$T/o"; }
printf '{"format": "hypoload-res' >"$T/cut.json"
$P "$T/cut.json" >"$T/o" 2>&1; rc=$?
[ $rc = 2 ] && grep -q "cut.json: cannot read a results.json" "$T/o" && ok "truncated JSON: exit 2 naming it" || { bad "cut.json: exit $rc"; cat "$T/o"; }
$P "$T/missing.json" >"$T/o" 2>&1; rc=$?
[ $rc = 2 ] && grep -q "missing.json" "$T/o" && ok "missing file: exit 2 naming it" || { bad "missing file: exit $rc"; cat "$T/o"; }
$P >"$T/o" 2>&1; rc=$?
[ $rc = 2 ] && grep -q "^usage:" "$T/o" && ok "no argument: usage, exit 2" || bad "no argument: exit $rc"
exit $fail
