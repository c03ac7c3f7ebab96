#!/bin/sh
# walking_tracking.sh: `hypoload run` end to end on real data: the walking trial of OpenSim
# oracle case 01 (gait10dof18musc, 18 muscles) tracked by the paper's problem from both guesses
# (tests/validation/walking_tracking.study: 0.60-1.00 s, N = 10, surrogates on 1000 poses, to
# stay within a few minutes under ASan). Checks: both jobs converge, every tracked coordinate
# meets Hicks et al. 2015 (2 deg, 2 cm), the reserves pass (peak <= max(5 N m, 10 % NJM)) and
# stay under 2 N m, the two guesses reach the same cost, the kept guess is marked, the .sto
# files, results.json and the report are written, a rerun solves nothing, and
# `hypoload report STUDY --out DIR` rebuilds the report from DIR/results.json.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
export HYPOLOAD_STDLIB="$PWD/stdlib"
study=tests/validation/walking_tracking.study
O=${HYPOLOAD_ORACLE:-../shared/oracle}
oracle=$O/01_gait10dof18musc_walk
fails=0
ok() { echo "ok: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
check() { if eval "$1"; then ok "$2"; else fail "$2"; fi; }
if [ ! -d "$oracle" ]; then
  echo "SKIP: $oracle is absent (the OpenSim oracle lives beside the project in ../shared; HYPOLOAD_ORACLE sets the place)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out="$tmp/walk.out"

start=$(date +%s)
"$HYPOLOAD" run "$study" -j 2 --out "$out" --plain >"$tmp/run.txt" 2>"$tmp/err.txt"; rc=$?
echo "run: exit $rc in $(( $(date +%s) - start )) s"
check '[ $rc = 0 ]' "run exits 0"
check 'grep -q "^\[2/2\] solved" "$tmp/run.txt" && grep -q "2 jobs: 2 solved, 0 failed" "$tmp/run.txt"' \
  "both jobs solved"
check 'grep -q "walking/data_informed  iter [0-9]* *obj" "$tmp/run.txt" || grep -q "walking/zero  iter [0-9]* *obj" "$tmp/run.txt"' \
  "IPOPT iterations reported as progress"
check '[ -s "$out/results.json" ] && [ -s "$out/report/report.html" ] && [ -s "$out/report/table2_joints.md" ] &&
       [ -s "$out/report/jobs.md" ] && [ -s "$out/manifest.json" ]' "results.json, manifest and report written"
n_sto=$(ls "$out"/cache/*/states.sto "$out"/cache/*/controls.sto "$out"/cache/*/muscle_forces.sto \
  "$out"/cache/*/joint_reactions.sto "$out"/cache/*/job_result.json 2>/dev/null | wc -l)
check '[ "$n_sto" = 10 ]' "each job wrote states, controls, muscle forces, joint reactions and its record"
check 'ls "$out"/report/trials/*.sto >/dev/null 2>&1' "the report has the kept trial's .sto"
check 'grep -q "^nRows=10" "$out"/cache/*/muscle_forces.sto && grep -q "vasti_r" "$out"/cache/*/muscle_forces.sto' \
  "muscle forces .sto: 10 mesh points, muscle columns"
check '(for f in "$out"/cache/*/states.sto; do tail -n 1 "$f" | awk "{exit !(\$1 > 0.96 - 1e-9 && \$1 < 0.96 + 1e-9)}" || exit 1; done)' \
  "states .sto: the last row is the last mesh point t = 0.96 s, not the window's end"

python3 - "$out/results.json" >"$tmp/py.txt" 2>&1 <<'EOF'
import json, math, sys
r = json.load(open(sys.argv[1]))
jobs = r["jobs"]
bad = []
def need(cond, what):
    if not cond: bad.append(what)
need(len(jobs) == 2, "two jobs")
need(sorted(j["guess"] for j in jobs) == ["data_informed", "zero"], "one job per guess")
for j in jobs:
    g = j["guess"]
    need(j["status"] == "converged", g + " converged")
    need(j["ipopt"]["status"] == 0 and j["ipopt"]["iterations"] > 0, g + " IPOPT status 0")
    need(j["tracking_pass"], g + " tracking passes")
    for t in j["tracking"]:
        if t["kind"] == "rotation": need(t["rmse"] <= 2.0, "%s %s %.2f deg <= 2" % (g, t["signal"], t["rmse"]))
        if t["kind"] == "translation": need(t["rmse"] <= 0.02, "%s %s %.3f m <= 0.02" % (g, t["signal"], t["rmse"]))
    need(len([t for t in j["tracking"] if t["kind"] in ("rotation", "translation")]) == 10, g + " 10 coordinates")
    need(j["reserves_pass"] and len(j["reserves"]) == 6, g + " 6 reserves pass")
    need(all(v["peak_reserve"] < 2.0 for v in j["reserves"]), g + " reserves under 2 N m")
    need(len(j["quadriceps"]) == 3, g + " quadriceps rect_fem_r, vasti_r and their sum")
    need(all(q["peak"] > 10 for q in j["quadriceps"]), g + " quadriceps forces positive")
    need(j["joints"][1]["jrf_peak"] > 1.0, g + " knee compression above 1 BW in stance")
    names = list(j["terms"].keys())
    need(names == ["effort", "rotations", "translations", "grf", "moments", "accelerations", "tendon_force_rates",
                   "activation_rates", "reserves", "torque_activation"], g + " cost terms named as the protocol's: %s" % names)
    need(abs(sum(j["terms"].values()) - j["cost"]) <= 1e-9 * abs(j["cost"]), g + " cost terms add up to the cost")
    need(all(v > 0 for v in j["terms"].values()), g + " every term of the protocol costs something")
    need(abs(j["series"]["time"][-1] - 0.96) < 1e-9 and len(j["series"]["time"]) == 10, g + " series: the 10 mesh points")
c = [j["cost"] for j in jobs]
need(abs(c[0] - c[1]) <= 1e-4 * abs(c[0]), "both guesses reach the same cost (%s)" % c)
need(sum(1 for j in jobs if j["kept"]) == 1, "exactly one kept job")
kept = [j for j in jobs if j["kept"]][0]
need(kept["cost"] == min(c), "the kept job has the lower cost")
cond = r["conditions"][0]
need(cond["n_jobs"] == 1 and cond["joints"][1]["jrf_peak"]["n"] == 1, "condition summary over the kept job")
print("costs %s, kept %s" % (c, kept["guess"]))
for b in bad: print("problem: " + b)
sys.exit(1 if bad else 0)
EOF
prc=$?
cat "$tmp/py.txt"
check '[ $prc = 0 ]' "results.json: converged, Hicks thresholds met, reserves small, same cost, kept guess"

# A rerun solves nothing and rewrites the same results.
cp "$out/results.json" "$tmp/first.json"
"$HYPOLOAD" run "$study" -j 2 --out "$out" --plain >"$tmp/run2.txt" 2>&1; rc=$?
check '[ $rc = 0 ] && grep -q "2 jobs: 2 cached, 0 to run" "$tmp/run2.txt" && cmp -s "$out/results.json" "$tmp/first.json"' \
  "rerun: both cached, results.json identical"

# A damaged cache record (valid JSON, but not what the job wrote): the run reports the entry,
# moves it aside, solves the job again and writes a valid results.json (issue 23).
rec=$(ls "$out"/cache/*/job_result.json | head -n 1)
printf '{"format": "hypoload-results", "schema_version": 1, "jobs": [{"subject": 3}]}' >"$rec"
"$HYPOLOAD" run "$study" -j 2 --out "$out" --plain >"$tmp/run3.txt" 2>"$tmp/err3.txt"; rc=$?
check '[ $rc = 0 ] && grep -q "damaged cache entry of .*do not match" "$tmp/err3.txt" && grep -q "2 jobs: 1 cached, 1 to run" "$tmp/run3.txt" &&
       ls -a "$out/cache" | grep -q "^\.damaged-" && python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$out/results.json"' \
  "damaged job record: reported, moved aside, solved again; results.json valid"

# An adaptation block added to the study changes no job (the solves come from the cache) and
# gives the condition a prescription: repetitions = sigma* / S, S the supra-threshold integral
# of the normalised quadriceps force over the window (FORMULATION 8.3, closed form for sigma*).
# The variant lives beside the study so that its relative paths, hence the job hashes, match.
adapt_study="tests/validation/.walking_adapt_$$.study"
trap 'rm -rf "$tmp" "$adapt_study"' EXIT
cp "$study" "$adapt_study"
printf '%s\n' 'adaptation quadriceps {' '  model = "wisdom2015"' '  muscles = ["rect_fem_r", "vasti_r"]' \
  '  threshold = 0.05' '  target = 3.37 %' '  max_size = 2.0' '  delta = 33.5798916775' \
  '  tau = 316.3175158905 s' '}' >>"$adapt_study"
"$HYPOLOAD" run "$adapt_study" -j 2 --out "$out" --plain >"$tmp/run4.txt" 2>&1; rc=$?
check '[ $rc = 0 ] && grep -q "2 jobs: 2 cached, 0 to run" "$tmp/run4.txt"' "adaptation block added: nothing re-solved"
cat >"$tmp/rx.py" <<'EOF'
import json, math, sys
r = json.load(open(sys.argv[1]))
j = [j for j in r["jobs"] if j["kept"]][0]
rx = r["conditions"][0]["prescription"]
s = j["series"]
f = [c for c in s["columns"] if c["group"] == "adapt"][0]["values"]
t, F0, S = s["time"], 0.05, 0.0
for i in range(len(t) - 1):
    a, b = max(t[i], j["window"][0]), min(t[i + 1], j["window"][1])
    n = 2000
    for k in range(n if b > a else 0):  # (F - F0)+ of the piecewise-linear F, fine midpoint sum
        x = a + (k + 0.5) * (b - a) / n
        S += max(f[i] + (f[i + 1] - f[i]) * (x - t[i]) / (t[i + 1] - t[i]) - F0, 0.0) * (b - a) / n
tau, delta, cmax, cstar = 316.3175158905, 33.5798916775, 2.0, 1.0337
u = (cmax - cstar) / (cmax - 1)
reps = tau * (cmax - 1) * (u ** (1 - delta) - 1) / (delta - 1) / S
print("S %.6g s: expected %.2f repetitions; results.json %s" % (S, reps, rx and rx["reps_mean"]))
ok = (rx is not None and rx["status"] == "ADAPT_OK" and abs(rx["reps_mean"] - reps) <= 5e-3 * reps
      and rx["sets_per_session"] == math.ceil(rx["reps_mean"] / 36))
sys.exit(0 if ok else 1)
EOF
python3 "$tmp/rx.py" "$out/results.json" >"$tmp/py2.txt" 2>&1; prc=$?
cat "$tmp/py2.txt"
check '[ $prc = 0 ] && grep -q "^| 1 g | 1 |" "$out/report/prescription.md"' \
  "prescription: repetitions = sigma*/S (closed form), sets = ceil(reps / 36), in the report"
rm -f "$adapt_study"

# The report from the study's output folder.
rm -rf "$out/report"
"$HYPOLOAD" report "$study" --out "$out" >"$tmp/rep.txt" 2>&1; rc=$?
check '[ $rc = 0 ] && [ -s "$out/report/report.html" ] && grep -q "report.html" "$tmp/rep.txt"' \
  "hypoload report STUDY --out DIR rebuilds DIR/report"
"$HYPOLOAD" report "$study" --out "$tmp/none" >"$tmp/rep2.txt" 2>&1; rc=$?
check '[ $rc = 1 ] && grep -q "no results yet" "$tmp/rep2.txt"' "report of a folder without results: exit 1, says so"

[ $fails = 0 ] && echo "walking_tracking: all passed" || echo "walking_tracking: $fails failed"
[ $fails = 0 ]
