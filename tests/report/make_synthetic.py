#!/usr/bin/env python3
"""make_synthetic.py: writes tests/report/synthetic_results.json and the tables the report must
produce from it (tests/report/expected/*.csv).

Every value here is SYNTHETIC: analytic signals (half-sines, sin^2) with made-up amplitudes that
scale with gravity, not a solved study. The per-job peaks and impulses are the closed forms of
those signals (half-sine of amplitude P over contact Tc: peak P, impulse 2 P Tc / pi; sin^2 of
amplitude B over the cycle T: impulse B T / 2), and the expected tables are their mean and
sample SD over each condition's kept, converged trials, computed here independently of the C
code. Run from the project root:  python3 tests/report/make_synthetic.py [OUTDIR]
"""
import json
import math
import os
import statistics
import sys

OUT = sys.argv[1] if len(sys.argv) > 1 else "tests/report"
T, TC, TD1 = 0.5, 0.3, 0.15          # cycle, contact, first touchdown (s)
TD2 = TD1 + T
N, DT = 161, 0.005                   # samples over [0, 0.8] s
MASS = 75.0                          # kg
JOINTS = ["hip", "knee", "ankle"]
MUSCLES = ["RF", "VL", "VI", "VM"]
QW = [0.15, 0.35, 0.25, 0.25]        # share of the quadriceps force per muscle
GRAVITIES = [1.0, 0.17, 0.37, 0.25, 0.5]   # file order differs from report order on purpose
NTRIALS = 3


def half_sine(t, amp):
    """amp sin(pi (t - td) / TC) during each contact (touchdowns every T from TD1), else 0."""
    u = (t - TD1) % T
    return amp * math.sin(math.pi * u / TC) if u < TC else 0.0


def job(g, k):
    s = 1.0 + 0.08 * math.sin(1.7 * k + 3.1 * g)  # trial-to-trial variation
    P = 2.8 * g ** 0.6 * s                        # GRF peak, BW
    A, B, C = 40 * s * g ** 0.3, 150 * s * g, 200 * s * g   # hip, knee, ankle moment amplitudes, N*m
    JK = [4.5, 3.0, 2.5]                          # JRF = JK x GRF shape, BW
    Q = 1500 * s * g                              # quadriceps total, N
    time = [i * DT for i in range(N)]
    cols = []

    def col(name, group, unit, f):
        cols.append({"name": name, "group": group, "unit": unit, "values": [round(f(t), 7) for t in time]})

    def ucyc(t):
        return ((t - TD1) % T) / T

    col("vertical", "grf", "BW", lambda t: half_sine(t, P))
    col("hip", "angle", "rad", lambda t: 0.35 + 0.15 * s * math.cos(2 * math.pi * ucyc(t)))
    col("knee", "angle", "rad", lambda t: -0.3 - 0.5 * s * math.sqrt(g) * math.sin(math.pi * ucyc(t)) ** 2)
    col("ankle", "angle", "rad", lambda t: 0.1 - 0.3 * s * g * math.sin(2 * math.pi * ucyc(t)))

    def hip_m(t):
        u = ucyc(t)
        return -A * math.sin(2 * math.pi * u) * (1.0 if u < 0.5 else 0.5)
    col("hip", "moment", "N*m", hip_m)
    col("knee", "moment", "N*m", lambda t: B * math.sin(math.pi * ucyc(t)) ** 2)
    col("ankle", "moment", "N*m", lambda t: half_sine(t, C))
    for jn, kf in zip(JOINTS, JK):
        col(jn, "jrf", "BW", lambda t, kf=kf: half_sine(t, kf * P))
    for m, w in zip(MUSCLES, QW):
        col(m, "activation", "", lambda t, w=w: 0.02 + min(0.95, 0.5 * w * s * (0.4 + g)) * math.sin(math.pi * ucyc(t)) ** 2)
    for m, w in zip(MUSCLES, QW):
        col(m, "quad", "N", lambda t, w=w: half_sine(t, w * Q))
    hs = 2 * TC / math.pi                         # impulse of a unit half-sine contact
    joints = [
        {"joint": "hip", "njm_peak": -A / MASS, "njm_impulse": -0.5 * A * T / math.pi / MASS,
         "njm_impulse_abs": 1.5 * A * T / math.pi / MASS, "njm_impulse_raw": -0.5 * A * T / math.pi,
         "jrf_peak": JK[0] * P, "jrf_impulse": JK[0] * P * hs},
        {"joint": "knee", "njm_peak": B / MASS, "njm_impulse": B * T / 2 / MASS,
         "njm_impulse_abs": B * T / 2 / MASS, "njm_impulse_raw": B * T / 2,
         "jrf_peak": JK[1] * P, "jrf_impulse": JK[1] * P * hs},
        {"joint": "ankle", "njm_peak": C / MASS, "njm_impulse": C * hs / MASS,
         "njm_impulse_abs": C * hs / MASS, "njm_impulse_raw": C * hs,
         "jrf_peak": JK[2] * P, "jrf_impulse": JK[2] * P * hs},
    ]
    quads = [{"muscle": m, "peak": w * Q, "impulse": w * Q * hs} for m, w in zip(MUSCLES, QW)]
    quads.append({"muscle": "sum", "peak": Q, "impulse": Q * hs})
    tracking = [
        {"signal": "knee_angle_r", "kind": "rotation", "unit": "deg", "rmse": 1.2 * s, "max_error": 2.9 * s,
         "threshold": 5.0, "pass": True},
        {"signal": "pelvis_ty", "kind": "translation", "unit": "m", "rmse": 0.011 * s, "max_error": 0.05 * s,
         "threshold": 0.02, "pass": True},
        {"signal": "ground_force_vy", "kind": "grf", "unit": "BW", "rmse": 0.03 * s, "max_error": 0.08,
         "threshold": 0.1, "pass": True},
    ]
    reserves = []
    for jn, amp in zip(["hip_flexion_r", "knee_angle_r", "ankle_angle_r"], [A, B, C]):
        peak_res = 3.0 * s
        limit = max(5.0, 0.1 * amp)
        reserves.append({"dof": jn, "peak_reserve": peak_res, "peak_njm": amp, "limit": limit,
                         "pass": peak_res <= limit})
    return {
        "subject": "synthetic01", "condition": "%gg" % g, "trial": "hop%d" % (k + 1), "guess": "data",
        "status": "converged", "kept": True,
        "ipopt": {"status": 0, "message": "Solve_Succeeded", "iterations": 200 + 17 * k},
        "solve_time": 10.0 + k, "message": "", "cost": 2.5 * s,
        "terms": {"effort": 1.0 * s, "track_q": 0.8, "track_grf": 0.5, "track_tau": 0.2},
        "body_mass": MASS, "window": [TD1, TD2], "touchdowns": [TD1, TD2],
        "grf": {"peak": P, "impulse": P * hs, "cycles": [{"peak": P, "impulse": P * hs}]},
        "tracking": tracking, "tracking_pass": all(t["pass"] for t in tracking),
        "reserves": reserves, "reserves_pass": all(r["pass"] for r in reserves),
        "joints": joints, "quadriceps": quads, "sto": "",
        "series": {"time": time, "columns": cols},
    }


def stat(xs):
    return {"mean": statistics.mean(xs), "sd": statistics.stdev(xs) if len(xs) > 1 else 0.0, "n": len(xs)}


def main():
    jobs = []
    for g in GRAVITIES:
        for k in range(NTRIALS):
            jobs.append(job(g, k))
        # the zero guess of trial 1 failed: listed, never summarised
        jobs.append({"subject": "synthetic01", "condition": "%gg" % g, "trial": "hop1", "guess": "zero",
                     "status": "failed", "kept": False,
                     "ipopt": {"status": -1, "message": "Maximum_Iterations_Exceeded", "iterations": 3000},
                     "solve_time": 60.0, "message": "largest violations: hill_equilibrium[12] 3.1e-03 (synthetic)",
                     "cost": 9.9})
    conditions = []
    for g in GRAVITIES:
        kept = [j for j in jobs if j["condition"] == "%gg" % g and j["kept"]]
        c = {"name": "%gg" % g, "gravity": g, "n_jobs": len(kept),
             "grf": {"peak": stat([j["grf"]["peak"] for j in kept]), "impulse": stat([j["grf"]["impulse"] for j in kept])},
             "joints": [{"joint": jn,
                         "njm_peak": stat([j["joints"][i]["njm_peak"] for j in kept]),
                         "njm_impulse": stat([j["joints"][i]["njm_impulse"] for j in kept]),
                         "jrf_peak": stat([j["joints"][i]["jrf_peak"] for j in kept]),
                         "jrf_impulse": stat([j["joints"][i]["jrf_impulse"] for j in kept])}
                        for i, jn in enumerate(JOINTS)],
             "quadriceps": [{"muscle": q, "peak": stat([j["quadriceps"][i]["peak"] for j in kept])}
                            for i, q in enumerate(MUSCLES + ["sum"])]}
        reps = 250.0 / g ** 1.5          # synthetic prescription, not from the adaptation model
        sets = math.ceil(reps / 12 / 3)
        c["prescription"] = {"n_hops": len(kept), "reps_mean": reps, "reps_sd": 0.1 * reps,
                             "stimulus_mean": 0.08 * g, "rep_duration": T, "sets_per_session": sets,
                             "sessions": 3, "weekly_sets": 3 * sets, "weekly_reps": 36 * sets,
                             "session_time": sets * 12 * T + (sets - 1) * 60.0,
                             "feasible": sets * 12 * T + (sets - 1) * 60.0 <= 3600, "c_end": 1.0337,
                             "status": "ADAPT_OK"}
        conditions.append(c)
    doc = {"format": "hypoload-results", "schema_version": 1,
           "study": "synthetic (tests/report/make_synthetic.py; not a solved study)",
           "hypoload_version": "synthetic", "joints": JOINTS, "muscles": MUSCLES,
           "adaptation": {"law": "wisdom2015", "tau": 316.3175, "delta": 33.5798916775, "c_max": 2.0,
                          "threshold": 0.2, "target": 0.0337, "disuse_rate": 0.0, "disuse_floor": 1.0,
                          "baseline_csa": 144.6, "reps_per_set": 12, "sessions_per_week": 3, "weeks": 1.0,
                          "set_rest": 60.0, "session_budget": 3600.0, "max_reps": 100000.0},
           "conditions": conditions, "jobs": jobs}
    with open(os.path.join(OUT, "synthetic_results.json"), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")

    order = sorted(conditions, key=lambda c: c["gravity"])
    ex = os.path.join(OUT, "expected")
    os.makedirs(ex, exist_ok=True)

    def ms(st):
        return ["%.12g" % st["mean"], "%.12g" % st["sd"]]

    def write(name, head, rows):
        with open(os.path.join(ex, name), "w") as f:
            f.write(",".join(head) + "\n")
            for r in rows:
                f.write(",".join(str(x) for x in r) + "\n")

    write("table1_grf.csv", ["condition", "gravity", "n", "grf_peak_mean", "grf_peak_sd", "grf_impulse_mean", "grf_impulse_sd"],
          [[c["name"], c["gravity"], c["n_jobs"]] + ms(c["grf"]["peak"]) + ms(c["grf"]["impulse"]) for c in order])
    head = ["quantity", "condition", "gravity", "n"]
    for jn in JOINTS:
        head += [jn + "_peak_mean", jn + "_peak_sd", jn + "_impulse_mean", jn + "_impulse_sd"]
    rows = []
    for q, key in (("NJM", "njm"), ("JRF", "jrf")):
        for c in order:
            row = [q, c["name"], c["gravity"], c["n_jobs"]]
            for jt in c["joints"]:
                row += ms(jt[key + "_peak"]) + ms(jt[key + "_impulse"])
            rows.append(row)
    write("table2_joints.csv", head, rows)
    head = ["condition", "gravity", "n"]
    for q in MUSCLES + ["sum"]:
        head += [q + "_peak_mean", q + "_peak_sd"]
    write("quadriceps.csv", head,
          [[c["name"], c["gravity"], c["n_jobs"]] + sum((ms(q["peak"]) for q in c["quadriceps"]), []) for c in order])
    # the band over hops: mean -+ SD repetitions and the sets each implies (adapt_sets_for)
    def sets_for(reps, sessions):
        return max(1, math.ceil(reps * (1 - 1e-4) / (12.0 * sessions)))
    write("prescription.csv", ["condition", "gravity", "hops", "reps_mean", "reps_sd", "sets_per_session", "sessions",
                               "weekly_sets", "weekly_reps", "session_time_s", "c_end", "feasible",
                               "reps_low", "reps_high", "sets_low", "sets_high"],
          [[c["name"], c["gravity"], p["n_hops"], "%.12g" % p["reps_mean"], "%.12g" % p["reps_sd"], p["sets_per_session"],
            p["sessions"], p["weekly_sets"], p["weekly_reps"], "%.12g" % p["session_time"], p["c_end"],
            "yes" if p["feasible"] else "no",
            "%.12g" % max(0.0, p["reps_mean"] - p["reps_sd"]), "%.12g" % (p["reps_mean"] + p["reps_sd"]),
            sets_for(max(0.0, p["reps_mean"] - p["reps_sd"]), p["sessions"]), sets_for(p["reps_mean"] + p["reps_sd"], p["sessions"])]
           for c in order for p in [c["prescription"]]])


main()
