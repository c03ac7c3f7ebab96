#!/bin/sh
# lang_study.sh: the bundled example study (studies/hopping_hypogravity.study, Cowburn et al.
# 2024) checks and evaluates to the paper's plan: one subject of 79.9 kg and 1.82 m, five gravity
# conditions with the body-weight support (1 - level) * m * g0 on the pelvis, touchdown-to-
# touchdown cropping with 0.15 s before and after, the tracking problem of the protocol (mesh 50,
# Radau degree 3, two guesses, the paper's nine cost terms), the quadriceps adaptation
# (F0 = 0.2, +3.37 %, 12 reps, 3 sessions a week) and the report. Values are compared with
# numbers computed here, not with a golden copy of the output.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
study=studies/hopping_hypogravity.study
if ! "$HYPOLOAD" check "$study" >"$tmp/check.txt" 2>"$tmp/err"; then
  echo "FAIL: hypoload check $study:"; cat "$tmp/err"; exit 1
fi
echo "ok: hypoload check $study exits 0"
# the paper tracks the ID moments (Eq. 3, w3): every trial has its inverse dynamics; a copy of
# the study without them is told that cost.moments then tracks nothing
if grep -q "tracks no moments" "$tmp/check.txt"; then echo "FAIL: a trial of $study has no inverse dynamics"; exit 1; fi
grep -q "^  \[0.17 g\] hop_0.17g_01: " "$tmp/check.txt" && echo "ok: every trial loads with its inverse dynamics" ||
  { echo "FAIL: hop_0.17g_01 not loaded"; cat "$tmp/check.txt"; exit 1; }
sed '/inverse_dynamics = /d' "$study" >"$tmp/noid.study"
ln -s "$PWD/studies/hopping_hypogravity" "$tmp/hopping_hypogravity"
HYPOLOAD_STDLIB="$PWD/stdlib" "$HYPOLOAD" check "$tmp/noid.study" >"$tmp/noid.txt" 2>&1
rc=$?
if [ $rc -eq 0 ] && [ "$(grep -c 'note: no inverse dynamics .*cost.moments tracks no moments' "$tmp/noid.txt")" = 25 ]; then
  echo "ok: without inverse_dynamics check notes, for each of the 25 trials, that cost.moments tracks nothing"
else echo "FAIL: no note about the missing inverse dynamics (exit $rc)"; cat "$tmp/noid.txt"; exit 1; fi
# the subject's muscle_strength = by_volume(...) sets F_M0 from Handsfield volumes, which needs
# Rajagopal-style muscle names: the bundled model has them (no warning); a copy of the study on
# gait10dof18musc (hamstrings_r, vasti_r, ...) is warned at the subject's line, before any solve
if grep -q "Handsfield" "$tmp/err"; then echo "FAIL: check warns about the bundled model's muscle names"; cat "$tmp/err"; exit 1; fi
# (that model is OpenSim oracle data beside the project; without them this case is skipped)
skipped=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
case $O in /*) ;; *) O=$PWD/$O ;; esac
if [ -d "$O" ]; then
sed "s|model  = bundled(\"hopper2d\")|model = osim(\"$O/01_gait10dof18musc_walk/model/subject01.osim\")|" \
  "$study" >"$tmp/g10.study"
HYPOLOAD_STDLIB="$PWD/stdlib" "$HYPOLOAD" check "$tmp/g10.study" >/dev/null 2>"$tmp/g10.err"
rc=$?
if [ $rc -eq 0 ] && grep -q "^$tmp/g10.study:23:21: warning: subject 'P01': muscle_strength = by_volume(...): 16 of the 18 muscles .* (hamstrings_r, bifemsh_r, glut_max_r, iliopsoas_r, ...); a job that tracks one of them fails" "$tmp/g10.err"; then
  echo "ok: by_volume on a model without Handsfield names: a warning at the muscle_strength line"
else echo "FAIL: no warning about muscles without a volume fraction (exit $rc)"; cat "$tmp/g10.err"; exit 1; fi
else
  echo "SKIP: by_volume on a model without Handsfield names ($O is absent)"; skipped=1
fi
"$HYPOLOAD" plan "$study" --json >"$tmp/plan.json" 2>"$tmp/err" || { echo "FAIL: plan --json"; cat "$tmp/err"; exit 1; }
python3 - "$tmp/plan.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
bad = []
def check(cond, what):
    print(("ok: " if cond else "FAIL: ") + what)
    if not cond:
        bad.append(what)
def close(a, b, tol=1e-9):
    return abs(a - b) <= tol * max(1.0, abs(b))

G0 = 9.80665
s = p["subjects"]
check(len(s) == 1 and s[0]["name"] == "P01", "one subject P01")
check(close(s[0]["mass_kg"], 79.9) and close(s[0]["height_m"], 1.82), "subject 79.9 kg, 1.82 m")
check(close(s[0]["specific_tension_Pa"], 60e4), "specific tension 60 N/cm^2 = 6e5 Pa")

levels = [0.17, 0.25, 0.37, 0.50, 1.00]
c = p["conditions"]
check(len(c) == 5, "five conditions")
for cond, g in zip(c, levels):
    name = "%g g" % g
    check(cond["name"] == name, "condition named %r" % name)
    check(close(cond["gravity_m_s2"], G0), "%s: model gravity 1 g0" % name)
    sup = cond["support"]
    check(sup["kind"] == "vertical_force" and sup["body"] == "pelvis" and
          close(sup["force_N"], (1 - g) * 79.9 * G0),
          "%s: support (1 - %g) * 79.9 kg * g0 = %.6f N on the pelvis" % (name, g, (1 - g) * 79.9 * G0))
    check(cond["problem"] == "tracking", "%s: solved with problem tracking" % name)
t = p["trials"]
# one placeholder per condition without data, else its synthetic hops (25 after `make synth-data`)
check(5 <= len(t) <= 25 and all(x["crop"]["kind"] == "touchdown_to_touchdown" and
      close(x["crop"]["before_s"], 0.15) and close(x["crop"]["after_s"], 0.15) for x in t),
      "trials cropped touchdown to touchdown, 0.15 s before and after ([OPEN 3] default)")
check(all(x["motion"].startswith("studies/hopping_hypogravity/data/hop_") for x in t),
      "trial data under studies/hopping_hypogravity/data/")

pr = p["problems"]
check(len(pr) == 1 and pr[0]["name"] == "tracking", "one problem, tracking")
pr = pr[0]
check(pr["mesh"] == 50 and pr["degree"] == 3 and pr["scheme"] == "radau", "mesh 50, Radau degree 3")
check(pr["guesses"] == ["data_informed", "zero"], "both initial guesses")
check(close(pr["tol"], 1e-4) and pr["max_iter"] == 3000, "IPOPT tol 1e-4; the default study caps a guess at 3000 iterations (the protocol: 10000)")
names = [x["name"] for x in pr["costs"]]
want = ["effort", "rotations", "translations", "grf", "moments", "accelerations",
        "tendon_force_rates", "activation_rates", "reserves"]
check(sorted(names) == sorted(want), "the nine cost terms of paper Eqs. 2-4: %s" % ", ".join(names))
check(all(x["unit"] == "s" for x in pr["costs"]), "every cost term is an integral (unit s)")
weights = {x["name"]: x["text"].split(" *")[0] for x in pr["costs"]}
check(weights.get("translations") == "0.01" and weights.get("moments") == "10" and
      weights.get("effort") == "1", "weights w1 = 0.01 (translations), w2 = 1 (effort), w3 = 10 (moments)")

a = p["adaptations"]
check(len(a) == 1 and a[0]["name"] == "quadriceps", "one adaptation, quadriceps")
a = a[0]
check(a["muscles"] == ["recfem_r", "vaslat_r", "vasint_r", "vasmed_r"], "the four quadriceps muscles")
check(close(a["threshold"], 0.2) and close(a["target"], 0.0337), "F0 = 0.2, target 3.37 %")
check(a["reps_per_set"] == 12 and a["sessions_per_week"] == 3, "12 reps per set, 3 sessions a week")

r = p["reports"]
check(len(r) == 1 and len(r[0]["items"]) == 5, "one report with five items")
check([i["kind"] for i in r[0]["items"]] == ["table", "table", "table", "figure", "prescription"],
      "three tables, a figure and a prescription")
check(len(p["jobs"]) == 2 * len(t), "jobs: 1 subject x %d trials x 2 guesses" % len(t))
sys.exit(1 if bad else 0)
PY
rc=$?
[ $rc -eq 0 ] && [ $skipped -eq 1 ] && exit 77
exit $rc
