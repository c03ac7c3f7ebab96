#!/usr/bin/env python3
"""golden_tracked.py: key numbers of a `hypoload run` output directory of the reduced default
study (tests/golden/hopping_tracked.study) against the committed expected values
(tests/golden/tracked_expected.csv), within the tolerances stated there.

  golden_tracked.py OUT_DIR EXPECTED.csv            compare (exit 1 on any miss)
  golden_tracked.py OUT_DIR EXPECTED.csv --write [--study STUDY]   regenerate the expected file
                                                    (STUDY: the study its header names)

Per condition (gravity level), from the report's CSV tables (docs/REPORT.md): the job count and
how many converged (jobs.csv), vertical GRF peak and impulse (table1_grf.csv), NJM and vertical
JRF peak and impulse of hip, knee and ankle (table2_joints.csv), peak force of each quadriceps
muscle and of their sum (quadriceps.csv), the prescription (prescription.csv: repetitions, sets
per session, sessions, weekly sets and repetitions, feasibility); from the kept job's series
(report/trials/*.sto): knee angle, knee JRF and summed quadriceps force at mid-stance (halfway
between touchdown and the measured GRF's take-off, so the instant does not depend on the solve)
and the peak knee flexion.
Also checked (not in the expected file): results.json's per-condition summaries equal the CSV
tables, every job converged, the 1 g prescription reproduces its anchor (252 repetitions) and
report.html exists."""
import csv, json, math, os, sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir, "tools"))
from stofile import read_sto, interp  # noqa: E402

BW = 79.9 * 9.81                       # N; the report's body weight (subject mass x 9.81)
TAKEOFF_BW = 20.0 / BW                 # the protocol's 20 N touchdown threshold, in BW
JOINTS = ["hip", "knee", "ankle"]
ANCHOR_REPS = 252                      # calibration.anchor_reps of stdlib/protocols/cowburn2024

# quantity prefix -> (kind, tolerance, absolute floor). "rel": |have - want| <= max(tol |want|,
# floor); "abs": <= tol. The header written into the expected file says why.
TOL = [
    ("jobs.", ("abs", 0, 0)),
    ("grf.peak", ("rel", 0.05, 0.01)),
    ("grf.impulse", ("rel", 0.05, 0.002)),
    ("njm.hip.peak", ("rel", 0.25, 0.03)),
    ("njm.", ("rel", 0.15, 0.03)),
    ("jrf.", ("rel", 0.10, 0.02)),
    ("quad.sum", ("rel", 0.10, 20.0)),
    ("quad.", ("rel", 0.20, 20.0)),
    ("rx.reps_mean", ("rel", 0.25, 0)),
    ("rx.sets_per_session", ("rel", 0.25, 1)),
    ("rx.sessions", ("abs", 0, 0)),
    ("rx.weekly", ("rel", 0.25, 3)),
    ("rx.feasible", ("abs", 0, 0)),
    ("curve.knee_angle", ("abs", 3.0, 0)),
    ("curve.knee_flexion", ("abs", 3.0, 0)),
    ("curve.knee_jrf", ("rel", 0.10, 0.05)),
    ("curve.quad_sum", ("rel", 0.15, 30.0)),
]

HEADER = """\
# {expected}: golden outputs of `hypoload run {study}`
# ({suite}). Regenerate after a deliberate change with the release binary:
#   make -j2 build/rel/hypoload && build/rel/hypoload run {study} --out /tmp/gt -j 2 &&
#   python3 tests/golden/golden_tracked.py /tmp/gt {expected} --write{study_opt}
# tolerance_kind rel: |value - expected| <= max(tolerance * |expected|, floor); abs: <= tolerance.
# inf (no stimulus above the threshold) must stay inf; an empty value (no sets) must stay empty.
# Why these tolerances (solver output differs in the last digits across machines, and IPOPT may
# stop at a slightly different point of a flat optimum, tol 1e-4):
#  jobs.*          exact: every job must converge.
#  grf.*           5 %: the vertical GRF is tracked (50 N scale). Caveat: hops have more than one
#                  local optimum (on the first data set the 0.5 g hop reached cost 10.60 or 10.25
#                  depending on the Hessian); a solve that lands on another one fails here, on purpose.
#  jrf.*           10 %: sums of muscle forces and GRF along the leg; moderately determined.
#  njm.*           15 %, floor 0.03 N m/kg (impulse 0.03 N m s/kg): net moments are tracked only
#                  through the kinematics here (no ID file), and impulses of a moment that changes
#                  sign are small differences of large parts. Hip NJM peaks 25 %: the hip moment
#                  is small in hopping and its signed peak moved 15 % at 1 g between solver paths.
#  quad.sum        10 %: the summed quadriceps force follows the knee moment.
#  quad.<muscle>   20 %, floor 20 N: how the four heads share the force is weakly determined on a
#                  20-interval mesh (the effort term is nearly flat along redistributions).
#  rx.*            25 % on repetitions and weekly volume (reps ~ 1/stimulus: the stimulus is the
#                  part of the normalised quadriceps force above the 20 % threshold, so a few % of
#                  force move it by more), floor 1 set; sessions and feasibility exact.
#  curve.*         knee angle at mid-stance and peak flexion 3 deg (tracked at 2 deg scale);
#                  knee JRF at mid-stance 10 %; summed quadriceps force at mid-stance 15 %
#                  (a single instant, linearly interpolated between mesh points).
"""


def tol_of(key):
    for prefix, v in TOL:
        if key.startswith(prefix):
            return v
    raise KeyError(key)


def num(s):
    """A CSV cell: '' -> NaN (missing, e.g. no sets), 'inf' -> inf, else float; yes/no -> 1/0."""
    s = s.strip()
    if s == "":
        return math.nan
    if s in ("yes", "no"):
        return 1.0 if s == "yes" else 0.0
    return float(s)


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


MESH = 20  # tests/golden/hopping_tracked.study's mesh (the mesh check re-solves on 2 x MESH)
CHECKS = []  # (condition, what, passed): invariants that hold whatever the solver's last digits


def check(cond, what, ok):
    CHECKS.append((cond, what, bool(ok)))


def close(a, b, rel=1e-6):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b)) + 1e-12


def metrics(out):
    rep = os.path.join(out, "report")
    res = json.load(open(os.path.join(out, "results.json")))
    got = {}
    check("*", "report.html written", os.path.isfile(os.path.join(rep, "report.html")))
    check("*", "mesh-check figure written", os.path.isfile(os.path.join(rep, "figures", "mesh.png")))
    for r in read_csv(os.path.join(rep, "jobs.csv")):
        c = r["condition"]
        got[(c, "jobs.n")] = got.get((c, "jobs.n"), 0) + 1
        got[(c, "jobs.converged")] = got.get((c, "jobs.converged"), 0) + (r["status"] == "converged")
    for r in read_csv(os.path.join(rep, "table1_grf.csv")):
        got[(r["condition"], "grf.peak")] = num(r["grf_peak_mean"])
        got[(r["condition"], "grf.impulse")] = num(r["grf_impulse_mean"])
    for r in read_csv(os.path.join(rep, "table2_joints.csv")):
        q = r["quantity"].lower()
        for j in JOINTS:
            for what in ("peak", "impulse"):
                got[(r["condition"], "%s.%s.%s" % (q, j, what))] = num(r["%s_%s_mean" % (j, what)])
    muscles = res["muscles"] + ["sum"]
    for r in read_csv(os.path.join(rep, "quadriceps.csv")):
        for m in muscles:
            got[(r["condition"], "quad.%s.peak" % m)] = num(r["%s_peak_mean" % m])
    for r in read_csv(os.path.join(rep, "prescription.csv")):
        for k in ("reps_mean", "sets_per_session", "sessions", "weekly_sets", "weekly_reps", "feasible"):
            got[(r["condition"], "rx." + k)] = num(r[k])
    # results.json agrees with the tables, every job converged, the anchor holds
    for c in res["conditions"]:
        n = c["name"]
        check(n, "results.json GRF peak = table1", close(c["grf"]["peak"]["mean"], got.get((n, "grf.peak"), math.nan)))
        for jr in c["joints"]:
            check(n, "results.json %s JRF peak = table2" % jr["joint"],
                  close(jr["jrf_peak"]["mean"], got.get((n, "jrf.%s.peak" % jr["joint"]), math.nan)))
        rx = c.get("prescription")
        check(n, "prescription present", rx is not None)
        if rx and c.get("gravity") == 1:
            check(n, "1 g prescription reproduces the anchor (%s reps)" % rx["reps_mean"],
                  abs(rx["reps_mean"] - ANCHOR_REPS) <= 0.5)
    for j in res["jobs"]:
        check(j["condition"], "job %s converged (%s)" % (j["trial"], j["status"]), j["status"] == "converged")
        if not (j.get("kept") and j["status"] == "converged"):
            continue
        # the mesh check (on by default): the 2N re-solve converged and compared the four outputs
        mesh = (j.get("checks") or {}).get("mesh") or []
        check(j["condition"], "mesh check of %s: 4 outputs on %s intervals" % (j["trial"], [m["count"] for m in mesh]),
              len(mesh) == 4 and all(m["count"] == 2 * MESH and m["value"] is not None for m in mesh))
        s = read_sto(os.path.join(rep, "trials", "%s_%s_%s_%s.sto" % (
            j["subject"], j["condition"].replace(" ", "_"), j["trial"], j["guess"])))
        t, td = s["time"], j["window"][0]
        ref = s["grf_ref.vertical_ref"]
        # take-off of the measured GRF: first downward crossing of 20 N after touchdown
        to = None
        for k in range(len(t) - 1):
            if t[k + 1] > td and ref[k] >= TAKEOFF_BW > ref[k + 1]:
                to = t[k] + (ref[k] - TAKEOFF_BW) / (ref[k] - ref[k + 1]) * (t[k + 1] - t[k])
                break
        check(j["condition"], "measured take-off found after touchdown", to is not None)
        if to is None:
            continue
        mid = 0.5 * (td + to)
        quad = [sum(v) for v in zip(*(s["quad." + m] for m in res["muscles"]))]
        c = j["condition"]
        got[(c, "curve.knee_angle_midstance_deg")] = interp(mid, t, s["angle.knee"]) * 180 / math.pi
        got[(c, "curve.knee_jrf_midstance_bw")] = interp(mid, t, s["jrf.knee"])
        got[(c, "curve.quad_sum_midstance_n")] = interp(mid, t, quad)
        got[(c, "curve.knee_flexion_peak_deg")] = -min(s["angle.knee"]) * 180 / math.pi
    return got


def fmt(v):
    if math.isnan(v):
        return ""
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return "%.6g" % v


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 1
    out, exp = sys.argv[1], sys.argv[2]
    got = metrics(out)
    if "--write" in sys.argv:
        study = sys.argv[sys.argv.index("--study") + 1] if "--study" in sys.argv[:-1] else None
        name = os.path.basename(study or "hopping_tracked.study")[:-len(".study")]
        suite = "tests/suites/golden_tracked.sh" if not study else "tests/suites/golden_%s.sh" % name.replace("_reduced", "")
        with open(exp, "w") as f:
            f.write(HEADER.format(expected=exp, study=study or "tests/golden/hopping_tracked.study", suite=suite,
                                  study_opt=" --study " + study if study else ""))
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["condition", "quantity", "value", "tolerance_kind", "tolerance", "floor"])
            for (c, k), v in sorted(got.items()):
                kind, tol, floor = tol_of(k)
                w.writerow([c, k, fmt(v), kind, tol, floor])
        print("wrote %s (%d values)" % (exp, len(got)))
        bad = sum(not ok for _, _, ok in CHECKS)
        for c, what, ok in CHECKS:
            if not ok:
                print("FAIL: %s %s" % (c, what))
        return 1 if bad else 0
    bad = 0
    with open(exp) as f:
        rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
    for r in rows:
        key = (r["condition"], r["quantity"])
        want = num(r["value"])
        tol, floor = float(r["tolerance"]), float(r["floor"])
        have = got.get(key)
        if math.isnan(want) or math.isinf(want):
            ok = have is not None and close(have, want)
            lim = 0.0
        else:
            lim = tol if r["tolerance_kind"] == "abs" else max(tol * abs(want), floor)
            ok = have is not None and not math.isnan(have) and abs(have - want) <= lim + 1e-12
        bad += not ok
        print("%s: %s %s = %s (expected %s +- %.3g)" % ("ok" if ok else "FAIL", key[0], key[1],
              "missing" if have is None else fmt(have), r["value"] or "(none)", lim))
    for key in sorted(set(got) - {(r["condition"], r["quantity"]) for r in rows}):
        print("note: %s %s = %s is not in the expected file" % (key[0], key[1], fmt(got[key])))
    for c, what, ok in CHECKS:
        bad += not ok
        print("%s: %s %s" % ("ok" if ok else "FAIL", c, what))
    print("%d of %d checks failed" % (bad, len(rows) + len(CHECKS)) if bad else
          "all %d checks passed" % (len(rows) + len(CHECKS)))
    return 1 if bad else 0


sys.exit(main())
