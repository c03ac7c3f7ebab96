#!/usr/bin/env python3
"""gait2392_compare.py: figures of a `hypoload run` of gait2392_walking.study (oracle case 03,
docs/VALIDATION.md "3-D walking (gait2392, 92 muscles)"): per job the solver figures; for the
kept job (or every converged job with --all) the tracking RMSE of every coordinate against Hicks
et al. 2015's thresholds, the reserves, the hip_r joint reaction against OpenSim's JointReaction
(expressed in the femur frame through `hypoload bodykin` of the solved states) and the muscle
forces against OpenSim static optimisation (peaks, RMS difference, Pearson correlation).

usage: gait2392_compare.py OUT_DIR ORACLE_CASE03_DIR HYPOLOAD MODEL.osim [--all] [--table]
  --all    every converged job, not only the kept one (for the guess and mesh comparisons)
  --table  the full per-muscle table (else the summary and the largest muscles)
"""
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from walking_compare import interp, ipopt_cpu, pearson, read_sto  # noqa: E402

G = 9.81  # body weight = mass x 9.81 N, as results.json


def rot_xyz(a, b, c):
    """Body-fixed X-Y-Z angles (rad) to the body -> ground rotation, rows."""
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    return [[cb * cc, -cb * sc, sb],
            [ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb],
            [sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb]]


def compare_series(ts, ours, ref_t, ref):
    """Our values at ts against the reference interpolated there: (RMS diff, our peak |.|, ref
    peak |.|, correlation, n)."""
    xs, ys = [], []
    for t, v in zip(ts, ours):
        y = interp(t, ref_t, ref)
        if y is not None:
            xs.append(v)
            ys.append(y)
    if len(xs) < 3:
        return None
    rms = math.sqrt(sum((a - b) ** 2 for a, b in zip(xs, ys)) / len(xs))
    return rms, max(abs(a) for a in xs), max(abs(b) for b in ys), pearson(xs, ys), len(xs)


def hip_reaction(job_dir, hyp, model, ref):
    """Our hip_r force on the femur in the femur frame (N, per mesh time) and the reference's."""
    jr = read_sto(os.path.join(job_dir, "joint_reactions.sto"))
    with tempfile.TemporaryDirectory() as tmp:
        bk = os.path.join(tmp, "bk.sto")
        subprocess.run([hyp, "bodykin", model, "--coordinates", os.path.join(job_dir, "states.sto"), "-o", bk],
                       check=True, stdout=subprocess.DEVNULL)
        kin = read_sto(bk)
    t = jr["time"]
    f = {"fx": [], "fy": [], "fz": []}
    for k in range(len(t)):
        R = rot_xyz(*(math.radians(kin["femur_r_O" + a][k]) for a in "xyz"))
        fg = [jr["hip_r_on_femur_r_in_ground_f" + a][k] for a in "xyz"]
        for i, a in enumerate("xyz"):  # R^T f: ground -> femur
            f["f" + a].append(sum(R[j][i] * fg[j] for j in range(3)))
    f["|F|"] = [math.sqrt(x * x + y * y + z * z) for x, y, z in zip(f["fx"], f["fy"], f["fz"])]
    r = {a: ref["hip_r_on_femur_r_in_femur_r_" + a] for a in ("fx", "fy", "fz")}
    r["|F|"] = [math.sqrt(x * x + y * y + z * z) for x, y, z in zip(r["fx"], r["fy"], r["fz"])]
    return t, f, r


def solver_table(res, out):
    print("| guess | N | status | iterations | cost | CPU in IPOPT / in evaluations (s) | kept |")
    print("|---|---|---|---|---|---|---|")
    for j in res["jobs"]:
        cpu = ipopt_cpu(out, j)
        n = len(j["series"]["time"]) if j.get("series") else 0
        cost = "%.6g" % j["cost"] if j["cost"] is not None else "-"  # a job not run has none
        print("| %s | %d | %s | %s | %s | %s | %s |" % (j["guess"], n, j["status"], j["ipopt"]["iterations"],
                                                      cost, cpu, "yes" if j["kept"] else "no"))


def report_job(j, out, oracle, hyp, model, full_table):
    job_dir = os.path.join(out, os.path.dirname(j["sto"]))
    bw = j["body_mass"] * G
    print("\n### %s guess, N = %d, window %.3f-%.3f s\n" % (j["guess"], len(j["series"]["time"]), j["window"][0],
                                                           j["window"][1]))
    coords = [t for t in j["tracking"] if t["kind"] in ("rotation", "translation")]
    over = [t["signal"] for t in coords if t["rmse"] > (0.02 if t["kind"] == "translation" else 2.0)]
    print("tracking RMSE (Hicks et al. 2015: 2 deg, 2 cm): " + ", ".join(
        "%s %.2f%s" % (t["signal"], t["rmse"] * (100 if t["kind"] == "translation" else 1),
                       " cm" if t["kind"] == "translation" else "") for t in coords))
    print("%d of %d coordinates within the thresholds%s" % (len(coords) - len(over), len(coords),
                                                           (" (over: %s)" % ", ".join(over)) if over else ""))
    other = [t for t in j["tracking"] if t["kind"] not in ("rotation", "translation")]
    if other:
        print("other signals: " + ", ".join("%s %.3f %s" % (t["signal"], t["rmse"], t["unit"]) for t in other))
    worst = max(j["reserves"], key=lambda v: v["peak_reserve"]) if j["reserves"] else None
    print("reserves: %d, all pass the rule max(5 N m, 10 %% NJM): %s; largest peak %s" % (
        len(j["reserves"]), j["reserves_pass"],
        "%.2f N m (%s)" % (worst["peak_reserve"], worst["dof"]) if worst else "-"))
    ref = read_sto(os.path.join(oracle, "reference", "subject01_JointReaction_ReactionLoads.sto"))
    t, f, r = hip_reaction(job_dir, hyp, model, ref)
    print("\nhip_r reaction on the femur, femur frame, against OpenSim JointReaction (of OpenSim SO forces):\n")
    print("| component | RMS diff (N) | RMS diff (% of ref peak) | peak ours (N) | peak ref (N) | peak diff (% of ref peak) | correlation |")
    print("|---|---|---|---|---|---|---|")
    for a in ("fx", "fy", "fz", "|F|"):
        c = compare_series(t, f[a], ref["time"], r[a])
        if not c:
            continue
        rms, po, pr, cor, n = c
        print("| %s | %.0f | %.1f | %.0f (%.2f BW) | %.0f (%.2f BW) | %+.1f | %.2f |" % (
            a, rms, 100 * rms / pr, po, po / bw, pr, pr / bw, 100 * (po - pr) / pr, cor))
    ours = read_sto(os.path.join(job_dir, "muscle_forces.sto"))
    so = read_sto(os.path.join(oracle, "reference", "subject01_StaticOptimization_force.sto"))
    names = [n for n in ours if n != "time" and "." not in n and not n.endswith("_reserve")
             and not n.endswith("_actuator") and n in so]
    rows = []
    for n in names:
        c = compare_series(ours["time"], ours[n], so["time"], so[n])
        if c:
            rows.append((n,) + c)
    rs = sorted(x[4] for x in rows if not math.isnan(x[4]))
    med = (rs[(len(rs) - 1) // 2] + rs[len(rs) // 2]) / 2 if rs else float("nan")
    big = [x for x in rows if x[3] >= 500]
    print("\nmuscle force (tendon) against OpenSim SO (active force at the activation; passive not included):")
    print("%d muscles; %d correlate above 0.6, median r %.2f; of the %d with an SO peak >= 500 N, %d above 0.6 "
          "(median %.2f); sum of peaks ours %.0f N, SO %.0f N" % (
              len(rows), sum(1 for x in rows if x[4] > 0.6), med, len(big), sum(1 for x in big if x[4] > 0.6),
              sorted(x[4] for x in big)[len(big) // 2] if big else float("nan"),
              sum(x[2] for x in rows), sum(x[3] for x in rows)))
    print("\n| muscle | peak F (N) | peak SO (N) | RMS diff (N) | correlation |")
    print("|---|---|---|---|---|")
    for x in (rows if full_table else sorted(big, key=lambda x: -x[3])):
        print("| %s | %.0f | %.0f | %.0f | %.2f |" % (x[0], x[2], x[3], x[1], x[4]))


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 4:
        sys.stderr.write(__doc__)
        return 2
    out, oracle, hyp, model = args
    res = json.load(open(os.path.join(out, "results.json")))
    solver_table(res, out)
    jobs = [j for j in res["jobs"] if j["status"] == "converged" and ("--all" in sys.argv or j["kept"])]
    if not jobs:
        print("no converged job")
        return 1
    for j in jobs:
        report_job(j, out, oracle, hyp, model, "--table" in sys.argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
