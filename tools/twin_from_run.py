#!/usr/bin/env python3
"""twin_from_run.py: the twin experiment of the default study from a finished `hypoload run`.

For every trial, the kept job's muscle forces (muscle_forces.sto) and knee reaction
(joint_reactions.sto) are compared with the synthetic participant's true values
(<data>/<trial>_truth.sto, linear interpolation onto the job's mesh times, over the analysed
touchdown-to-touchdown cycle): RMS error per muscle in N and in % of its true peak, and the knee
joint reaction's vertical component (force on the tibia, ground frame) in BW. Then mean over the
trials of each gravity level, against the goals of issue 10 (quadriceps within 10 % of peak,
knee JRF within 0.3 BW).

  python3 tools/twin_from_run.py RUN_DIR DATA_DIR [--csv OUT.csv]
  e.g. hypoload run studies/hopping_hypogravity.study --out /tmp/full -j 2 &&
       python3 tools/twin_from_run.py /tmp/full studies/hopping_hypogravity/data"""
import csv, glob, json, math, os, sys

from stofile import interp, read_sto

QUADS = ["recfem_r", "vaslat_r", "vasint_r", "vasmed_r"]
OTHERS = ["glmax_r", "bflh_r", "gasmed_r", "soleus_r", "tibant_r"]
BW = 79.9 * 9.81


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")


def main():
    run, data = sys.argv[1], sys.argv[2]
    out_csv = sys.argv[sys.argv.index("--csv") + 1] if "--csv" in sys.argv else None
    res = json.load(open(os.path.join(run, "results.json")))
    kept = {(j["trial"]): j for j in res["jobs"] if j.get("kept")}
    dirs = {}  # (subject, condition, trial, guess) -> job folder; keys are subject/condition/trial/problem/guess
    for jf in glob.glob(os.path.join(run, "cache", "*", "job.json")):
        k = json.load(open(jf)).get("key", "").split("/")
        if len(k) == 5:
            dirs[(k[0], k[1], k[2], k[4])] = os.path.dirname(jf)
    rows = []
    for trial, j in sorted(kept.items()):
        d = dirs.get((j["subject"], j["condition"], trial, j["guess"]))
        if not d:
            print("%s: no job folder" % trial, file=sys.stderr)
            continue
        mf = read_sto(os.path.join(d, "muscle_forces.sto"))
        jr = read_sto(os.path.join(d, "joint_reactions.sto"))
        tr = read_sto(os.path.join(data, trial + "_truth.sto"))
        td = j.get("touchdowns") or []
        t0, t1 = (td[0], td[1]) if len(td) >= 2 else (mf["time"][0], mf["time"][-1])
        idx = [k for k, t in enumerate(mf["time"]) if t0 - 1e-9 <= t <= t1 + 1e-9]
        row = {"trial": trial, "condition": j["condition"], "guess": j["guess"], "points": len(idx)}
        for m in QUADS + OTHERS:
            true = [interp(mf["time"][k], tr["time"], tr[m + ".tendon_force"]) for k in idx]
            err = [mf[m][k] - v for k, v in zip(idx, true)]
            pk = max(abs(v) for v in true) if true else float("nan")
            row[m + "_rms_N"] = rms(err)
            row[m + "_rms_pct"] = 100 * rms(err) / pk if pk > 0 else float("nan")
        qt = [sum(interp(mf["time"][k], tr["time"], tr[m + ".tendon_force"]) for m in QUADS) for k in idx]
        qe = [sum(mf[m][k] for m in QUADS) - v for k, v in zip(idx, qt)]
        row["quads_sum_rms_pct"] = 100 * rms(qe) / max(qt) if qt and max(qt) > 0 else float("nan")
        # the truth's knee_r.reaction_fy is the force on the child (tibia) in ground, like ours
        kt = [interp(mf["time"][k], tr["time"], tr["knee_r.reaction_fy"]) for k in idx]
        ke = [jr["knee_r_on_tibia_r_in_ground_fy"][k] - v for k, v in zip(idx, kt)]
        row["knee_jrf_rms_bw"] = rms(ke) / BW
        row["knee_jrf_true_peak_bw"] = max(abs(v) for v in kt) / BW if kt else float("nan")
        rows.append(row)
    levels = sorted({r["condition"] for r in rows}, key=lambda c: float(c.split()[0]))
    print("| level | trials | quadriceps RMS, % of peak (RF / VL / VI / VM; sum) | knee JRF RMS, BW (true peak) | goals met |")
    print("|---|---|---|---|---|")
    for c in levels:
        rr = [r for r in rows if r["condition"] == c]
        mean = lambda k: sum(r[k] for r in rr) / len(rr)
        q = [mean(m + "_rms_pct") for m in QUADS]
        ok = max(q) <= 10 and mean("knee_jrf_rms_bw") <= 0.3
        print("| %s | %d | %s; %.1f | %.2f (%.2f) | %s |" % (c, len(rr), " / ".join("%.1f" % v for v in q),
              mean("quads_sum_rms_pct"), mean("knee_jrf_rms_bw"), mean("knee_jrf_true_peak_bw"), "yes" if ok else "no"))
    if out_csv:
        with open(out_csv, "w") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()), lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
    return 0


sys.exit(main())
