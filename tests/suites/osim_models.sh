#!/bin/sh
# osim_models.sh: users' own full-body OpenSim models through `hypoload check` and `hypoload run`:
# Rajagopal et al. 2016 and its Lai-Uhlrich 2023 update (../shared/oracle/models: 39
# coordinates, 80 Millard muscles, wrap cylinders, the patella coupled to the knee by a
# CoordinateCouplerConstraint). Each gets a standing trial made from the model itself
# (tests/validation/osim_standing.py: its own kinematics, balanced GRF, its own inverse dynamics
# by `hypoload id`) and the cowburn2024 tracking study of it. Both models check and their
# problem builds (one IPOPT iteration: every input read, 80 muscle surrogates fitted, the
# NLP built and evaluated); Rajagopal2016 is also solved on a tiny mesh (0.40-0.60 s, N = 3,
# surrogates on 200 poses) and must converge with tracking and reserves within their rules.
# docs/VALIDATION.md "Users' full-body models".
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
export HYPOLOAD_STDLIB="$PWD/stdlib"
O=${HYPOLOAD_ORACLE:-../shared/oracle}
fails=0
ok() { echo "ok: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
check() { if eval "$1"; then ok "$2"; else fail "$2"; fi; }
if [ ! -f "$O/models/Rajagopal2016.osim" ] || [ ! -f "$O/models/RajagopalLaiUhlrich2023.osim" ]; then
  echo "SKIP: $O/models is absent (the OpenSim oracle lives beside the project in ../shared; HYPOLOAD_ORACLE sets the place)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

for model in Rajagopal2016 RajagopalLaiUhlrich2023; do
  d="$tmp/$model"
  if [ $model = Rajagopal2016 ]; then iters=3000; else iters=1; fi
  python3 tests/validation/osim_standing.py "$O/models/$model.osim" "$d" "$HYPOLOAD" 1.0 3 200 $iters \
    >"$d.gen.txt" 2>&1; rc=$?
  check '[ $rc = 0 ] && [ -s "$d/id.sto" ]' "$model: synthetic standing trial and its inverse dynamics written"
  sed -i -e 's/^  window = .*/  window = [0.40 s, 0.60 s]/' "$d/study.study"
  "$HYPOLOAD" check "$d/study.study" >"$d.check.txt" 2>&1; rc=$?
  check '[ $rc = 0 ] && grep -q "1 loaded, 0 missing, 0 failed" "$d.check.txt"' "$model: hypoload check passes"
  start=$(date +%s)
  "$HYPOLOAD" run "$d/study.study" -j 1 --plain --only guess=data_informed --out "$d/out" >"$d.run.txt" 2>&1
  echo "$model: run in $(( $(date +%s) - start )) s"
  python3 - "$d/out/results.json" "$iters" >"$d.py.txt" 2>&1 <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
j = [j for j in r["jobs"] if j["guess"] == "data_informed"][0]
bad = []
def need(c, what):
    if not c: bad.append(what)
names = [t["signal"] for t in j["tracking"] if t["kind"] in ("rotation", "translation")]
need("knee_angle_r_beta" not in names and "knee_angle_l_beta" not in names, "the coupled patella coordinates are not tracked")
need(len(names) == 37, "37 tracked coordinates (39 less the two coupled): %d" % len(names))
if sys.argv[2] == "1":
    # built, evaluated, one IPOPT iteration: a failed job, stopped by the iteration limit
    need(j["status"] == "failed" and "iteration limit" in (j["message"] or ""), "built; stopped after 1 iteration: %s / %s" % (j["status"], j["message"]))
else:
    need(j["status"] == "converged" and j["ipopt"]["status"] == 0, "converged: %s %s" % (j["status"], j["message"]))
    need(j["tracking_pass"], "tracking within Hicks et al.'s thresholds")
    need(j["reserves_pass"] and len(j["reserves"]) >= 14, "reserves of the muscle-driven coordinates pass: %d" % len(j["reserves"]))
print("status %s, %s iterations, cost %s" % (j["status"], j["ipopt"]["iterations"], j["cost"]))
for b in bad: print("problem: " + b)
sys.exit(1 if bad else 0)
EOF
  prc=$?
  cat "$d.py.txt"
  check '[ $prc = 0 ]' "$model: results.json as expected"
  if [ $model = Rajagopal2016 ]; then
    mf=$(ls "$d"/out/cache/*/muscle_forces.sto 2>/dev/null | head -n 1)
    # quadriceps pull on the patella, whose coupler carries their moment to the knee
    check '[ -n "$mf" ] && python3 -c "
import sys; sys.path.insert(0, \"tests/validation\")
from walking_compare import read_sto
f = read_sto(sys.argv[1]); sys.exit(0 if max(f[\"vasint_r\"]) > 20 and len([n for n in f if n.endswith(\".active_fiber_force\")]) == 80 else 1)" "$mf"' \
      "Rajagopal2016: 80 muscles, the vasti (attached to the coupled patella) hold the flexed knee"
    jr=$(ls "$d"/out/cache/*/joint_reactions.sto | head -n 1)
    check 'head -n 7 "$jr" | tail -n 1 | grep -q "patellofemoral_r_on_patella_r_in_ground_fx"' "Rajagopal2016: patellofemoral joint reaction reported"
  fi
done
[ $fails = 0 ] && echo "osim_models: all passed" || echo "osim_models: $fails failed"
[ $fails = 0 ]
