#!/bin/sh
# gait2392_tracking.sh: `hypoload run` end to end on real 3-D data: the walking trial of OpenSim
# oracle case 03 (gait2392, 23 coordinates, 92 muscles; tests/validation/gait2392_walking.study)
# tracked by the paper's problem with the lab's inverse dynamics (`hypoload id`, 6 Hz), in a
# setting small enough for make test: part of the first right stance (0.60-0.80 s), N = 4,
# surrogates on 300 poses, the data-informed guess. `make validate-gait3d` (mk/gait3d.mk) solves
# the gait cycle at N = 50 from both guesses (docs/VALIDATION.md "3-D walking (gait2392, 92
# muscles)"). Checks: the job converges; all 23 coordinates meet Hicks et al. 2015 (2 deg,
# 2 cm); the reserves pass; 92 muscle forces are written; the hip_r joint reaction on the femur
# follows OpenSim's JointReaction (resultant: correlation above 0.8, peak within 25 %, RMS
# within 20 % of the reference peak at this coarse mesh); the muscle forces correlate with
# OpenSim's static optimisation (median r above 0.7).
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
export HYPOLOAD_STDLIB="$PWD/stdlib"
O=${HYPOLOAD_ORACLE:-../shared/oracle}
case "$O" in /*) ;; *) O="$PWD/$O" ;; esac
C=$O/03_joint_reaction_gait2392
fails=0
ok() { echo "ok: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
check() { if eval "$1"; then ok "$2"; else fail "$2"; fi; }
if [ ! -d "$C" ]; then
  echo "SKIP: $C is absent (the OpenSim oracle lives beside the project in ../shared; HYPOLOAD_ORACLE sets the place)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
model=$C/model/subject01_simbody_adjusted_StaticOp.osim
"$HYPOLOAD" id "$model" --coordinates "$C/input/subject01_walk1_Kinematics.sto" --loads "$C/input/foot_floor_loads.xml" \
  --filter 6 -o "$tmp/subject01_walk1_id.sto" >"$tmp/id.txt" 2>&1; rc=$?
check '[ $rc = 0 ] && grep -q "^nRows=1500" "$tmp/subject01_walk1_id.sto"' "the lab's inverse dynamics (hypoload id, 6 Hz)"
sed -e "s|ORACLE/|$C/|g" -e 's|^  mesh = 50|  mesh = 4|' \
  -e 's|^  window = .*|  window = [0.60 s, 0.80 s]\n  surrogate.samples = 300|' \
  tests/validation/gait2392_walking.study >"$tmp/gait.study"
"$HYPOLOAD" check "$tmp/gait.study" >"$tmp/check.txt" 2>&1; rc=$?
check '[ $rc = 0 ] && grep -q "1 loaded, 0 missing, 0 failed" "$tmp/check.txt"' "hypoload check passes"
start=$(date +%s)
"$HYPOLOAD" run "$tmp/gait.study" -j 1 --plain --only guess=data_informed --out "$tmp/out" >"$tmp/run.txt" 2>&1; rc=$?
echo "run: exit $rc in $(( $(date +%s) - start )) s"
check '[ $rc = 0 ] && grep -q "1 solved, 0 failed" "$tmp/run.txt"' "the job is solved"

python3 - "$tmp/out" "$C" "$HYPOLOAD" "$model" >"$tmp/py.txt" 2>&1 <<'EOF'
import json, os, sys
sys.path.insert(0, "tests/validation")
from gait2392_compare import compare_series, hip_reaction
from walking_compare import read_sto
out, case, hyp, model = sys.argv[1:5]
r = json.load(open(os.path.join(out, "results.json")))
j = [j for j in r["jobs"] if j["guess"] == "data_informed"][0]
bad = []
def need(c, what):
    if not c: bad.append(what)
need(j["status"] == "converged" and j["ipopt"]["status"] == 0, "converged: %s" % j["message"])
coords = [t for t in j["tracking"] if t["kind"] in ("rotation", "translation")]
need(len(coords) == 23, "23 coordinates tracked: %d" % len(coords))
for t in coords:
    lim = 0.02 if t["kind"] == "translation" else 2.0
    need(t["rmse"] <= lim, "%s RMSE %.3g <= %g" % (t["signal"], t["rmse"], lim))
need(j["reserves_pass"] and len(j["reserves"]) == 17, "17 reserves pass: %d %s" % (len(j["reserves"]), j["reserves_pass"]))
job = os.path.join(out, os.path.dirname(j["sto"]))
f = read_sto(os.path.join(job, "muscle_forces.sto"))
need(len([n for n in f if n.endswith(".active_fiber_force")]) == 92, "92 muscles in muscle_forces.sto")
ref = read_sto(os.path.join(case, "reference", "subject01_JointReaction_ReactionLoads.sto"))
t, ours, refs = hip_reaction(job, hyp, model, ref)
rms, po, pr, cor, n = compare_series(t, ours["|F|"], ref["time"], refs["|F|"])
print("hip_r |F|: RMS %.0f N (%.1f %% of the reference peak), peak %.0f vs %.0f N (%+.1f %%), r %.2f" % (
    rms, 100 * rms / pr, po, pr, 100 * (po - pr) / pr, cor))
need(cor > 0.8 and abs(po - pr) <= 0.25 * pr and rms <= 0.20 * pr, "hip_r reaction against OpenSim JointReaction")
so = read_sto(os.path.join(case, "reference", "subject01_StaticOptimization_force.sto"))
rs = sorted(c[3] for c in (compare_series(f["time"], f[m], so["time"], so[m]) for m in so if m in f and m != "time") if c and c[3] == c[3])
med = rs[len(rs) // 2]
print("muscle forces against OpenSim SO: %d muscles, median r %.2f" % (len(rs), med))
need(len(rs) == 92 and med > 0.7, "muscle forces correlate with OpenSim SO")
for b in bad: print("problem: " + b)
sys.exit(1 if bad else 0)
EOF
prc=$?
cat "$tmp/py.txt"
check '[ $prc = 0 ]' "results: Hicks thresholds met, reserves pass, hip_r reaction and muscle forces follow OpenSim"
[ $fails = 0 ] && echo "gait2392_tracking: all passed" || echo "gait2392_tracking: $fails failed"
[ $fails = 0 ]
