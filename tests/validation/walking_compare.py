#!/usr/bin/env python3
"""walking_compare.py: figures of a `hypoload run` of walking_tracking.study (docs/VALIDATION.md
"Tracking"): per job the solver figures, tracking RMSE and reserves; for the kept job the muscle
tendon forces against OpenSim CMC's (oracle case 01), interpolated linearly at the mesh times:
peak of each, RMS difference and Pearson correlation per muscle, as a Markdown table.

usage: walking_compare.py OUT_DIR CMC_Actuation_force.sto [T_FROM]
  T_FROM: ignore mesh times before it (default 0.1 s: CMC's start-up transient, oracle README)
"""
import json
import math
import os
import sys


def read_sto(path):
    """OpenSim Storage: header lines up to 'endheader', a label line, rows of numbers."""
    with open(path) as f:
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip().lower() == "endheader")
    labels = lines[k + 1].split()
    rows = [[float(x) for x in l.split()] for l in lines[k + 2:] if l.strip()]
    cols = {lab: [r[i] for r in rows] for i, lab in enumerate(labels)}
    return cols


def interp(t, ts, ys):
    if t < ts[0] or t > ts[-1]:
        return None
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    if ts[hi] == ts[lo]:
        return ys[lo]
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return ys[lo] * (1 - w) + ys[hi] * w


def pearson(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def ipopt_cpu(out, j):
    """CPU seconds in IPOPT / in function evaluations of job j (its ipopt.txt), or "-"."""
    log = os.path.join(out, os.path.dirname(j.get("sto") or ""), "ipopt.txt")
    if not j.get("sto") or not os.path.exists(log):
        return "-"
    ip = ev = None
    for line in open(log):
        if line.startswith("Total CPU secs in IPOPT"):
            ip = float(line.split("=")[1])
        if line.startswith("Total CPU secs in NLP function evaluations"):
            ev = float(line.split("=")[1])
    return "%.1f / %.1f" % (ip, ev) if ip is not None and ev is not None else "-"


def main():
    out, cmc_path = sys.argv[1], sys.argv[2]
    t_from = float(sys.argv[3]) if len(sys.argv) > 3 else 0.1
    res = json.load(open(os.path.join(out, "results.json")))
    man = json.load(open(os.path.join(out, "manifest.json")))
    elapsed = {j["key"].split("/")[-1]: (j["record"] or {}).get("elapsed_s") for j in man["jobs"]}
    print("| guess | status | IPOPT status | iterations | solve wall (s) | job wall (s) | CPU in IPOPT / in evaluations (s) | cost | kept |")
    print("|---|---|---|---|---|---|---|---|---|")
    for j in res["jobs"]:
        cpu = ipopt_cpu(out, j)
        print("| %s | %s | %s | %s | %.1f | %s | %s | %.6g | %s |" % (
            j["guess"], j["status"], j["ipopt"]["status"], j["ipopt"]["iterations"], j["solve_time"],
            "%.1f" % elapsed[j["guess"]] if elapsed.get(j["guess"]) is not None else "-", cpu, j["cost"],
            "yes" if j["kept"] else "no"))
    kept = [j for j in res["jobs"] if j["kept"]]
    if not kept:
        print("no kept (converged) job")
        return 1
    k = kept[0]
    print("\nkept guess %s: window %.3f-%.3f s" % (k["guess"], k["window"][0], k["window"][1]))
    print("tracking RMSE: " + ", ".join(
        "%s %.2f%s" % (t["signal"], t["rmse"] * (100 if t["unit"] == "m" else 1),
                       " cm" if t["unit"] == "m" else " deg" if t["unit"] == "deg" else " " + t["unit"])
        for t in k["tracking"]))
    print("tracking pass: %s; reserves: %s (pass: %s)" % (k["tracking_pass"], ", ".join(
        "%s %.2f N m" % (v["dof"], v["peak_reserve"]) for v in k["reserves"]), k["reserves_pass"]))
    print("joints: " + ", ".join("%s NJM peak %.2f N m/kg, JRF peak %.2f BW" % (
        x["joint"], x["njm_peak"], x["jrf_peak"]) for x in k["joints"]))
    ours = read_sto(os.path.join(out, os.path.dirname(k["sto"]), "muscle_forces.sto"))
    cmc = read_sto(cmc_path)
    t = ours["time"]
    names = [n for n in ours if n != "time" and "." not in n and not n.endswith("_reserve")
             and not n.endswith("_actuator")]
    print("\nmuscle tendon force vs OpenSim CMC (mesh times >= %.2f s inside CMC's 0.03-2.494 s)\n" % t_from)
    print("| muscle | peak F (N) | peak CMC (N) | RMS diff (N) | correlation | n |")
    print("|---|---|---|---|---|---|")
    rs = []
    for n in names:
        if n not in cmc:
            continue
        xs, ys = [], []
        for ti, fi in zip(t, ours[n]):
            if ti < t_from:
                continue
            y = interp(ti, cmc["time"], cmc[n])
            if y is not None:
                xs.append(fi)
                ys.append(y)
        if len(xs) < 3:
            continue
        rms = math.sqrt(sum((a - b) ** 2 for a, b in zip(xs, ys)) / len(xs))
        r = pearson(xs, ys)
        rs.append(r)
        print("| %s | %.0f | %.0f | %.0f | %.2f | %d |" % (n, max(xs), max(ys), rms, r, len(xs)))
    srt = sorted(rs)
    med = (srt[(len(srt) - 1) // 2] + srt[len(srt) // 2]) / 2 if rs else float("nan")
    print("\n%d of %d muscles correlate above 0.6 (median r %.2f)" % (sum(1 for r in rs if r > 0.6), len(rs), med))
    return 0


if __name__ == "__main__":
    sys.exit(main())
