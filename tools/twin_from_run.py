#!/usr/bin/env python3
"""twin_from_run.py: the twin experiment of the default study from a finished `hypoload run`.

For every trial, the kept job's muscle forces (muscle_forces.sto) and knee reaction
(joint_reactions.sto) are compared with the synthetic participant's true values
(<data>/<trial>_truth.sto, linear interpolation onto the job's mesh times, over the analysed
touchdown-to-touchdown cycle): RMS error per muscle in N and in % of its true peak, and the knee
joint reaction's vertical component (force on the tibia, ground frame) in BW. Then mean over the
trials of each gravity level, against the goals of issue 10 (quadriceps within 10 % of peak,
knee JRF within 0.3 BW).

  python3 tools/twin_from_run.py RUN_DIR DATA_DIR [--guess NAME] [--csv OUT.csv]

--guess NAME compares that guess's job of every trial (e.g. data_informed) instead of the kept one,
which separates the keep-lowest-cost rule from the tracking itself.

Any model: the quadriceps are the study's (results.json "muscles", the adaptation block's), the
body weight is each job's body mass times 9.81 m/s^2, and the knee is the joint whose name starts
with "knee" on the hopping (right) side, in both files (planar hopper2d and the 3-D fullbody3d
alike). A third table gives every hop: RMS error per quadriceps muscle and of their sum, the peak
error (tracked peak - true peak, % of the true peak) and the knee JRF RMS, with the goals per hop.
  e.g. hypoload run studies/hopping_hypogravity.study --out /tmp/full -j 2 &&
       python3 tools/twin_from_run.py /tmp/full studies/hopping_hypogravity/data"""
import csv, glob, json, math, os, sys

from stofile import interp, read_sto

OTHERS = ["glmax_r", "bflh_r", "gasmed_r", "soleus_r", "tibant_r"]
G = 9.81
STANCE_N = 20.0
GOAL_PCT, GOAL_BW = 10.0, 0.3


def knee_column(names, suffix):
    """The right knee's column among names: 'knee_r...' (or 'knee...' not on the left) ending in suffix."""
    hits = [n for n in names if n.startswith("knee_r") and n.endswith(suffix)]
    hits = hits or [n for n in names if n.startswith("knee") and not n.startswith("knee_l") and n.endswith(suffix)]
    if not hits:
        raise SystemExit("twin_from_run: no right-knee column ending in '%s' among %d columns" % (suffix, len(names)))
    return sorted(hits, key=len)[0]


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")


def main():
    run, data = sys.argv[1], sys.argv[2]
    opt = lambda name: sys.argv[sys.argv.index(name) + 1] if name in sys.argv[:-1] else None
    out_csv, guess = opt("--csv"), opt("--guess")
    res = json.load(open(os.path.join(run, "results.json")))
    quads = list(res.get("muscles") or ["recfem_r", "vaslat_r", "vasint_r", "vasmed_r"])
    kept = {j["trial"]: j for j in res["jobs"] if (j["guess"] == guess if guess else j.get("kept"))}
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
        bw = float(j.get("body_mass") or 79.9) * G
        others = [m for m in OTHERS if m in mf and m + ".tendon_force" in tr]
        true = {m: [interp(mf["time"][k], tr["time"], tr[m + ".tendon_force"]) for k in idx] for m in quads + others}
        peak = {m: max(map(abs, v)) if v else float("nan") for m, v in true.items()}
        # the truth's knee_r.reaction_fy is the force on the child (tibia) in ground, like ours
        kt_col = knee_column(list(tr), ".reaction_fy")
        kj_col = knee_column([n for n in jr if "_in_ground_fy" in n], "_in_ground_fy")
        kt = [interp(mf["time"][k], tr["time"], tr[kt_col]) for k in idx]
        # phases of the truth: stance where its vertical GRF exceeds the tracking's 20 N threshold
        stance = [interp(mf["time"][k], tr["time"], tr["grf_vy"]) > STANCE_N for k in idx]
        for tag, sel in (("", None), ("_stance", True), ("_flight", False)):
            pts = [i for i in range(len(idx)) if sel is None or stance[i] == sel]
            for m in quads + ([] if tag else others):
                err = [mf[m][idx[i]] - true[m][i] for i in pts]
                if not tag:
                    row[m + "_rms_N"] = rms(err)
                row[m + tag + "_rms_pct"] = 100 * rms(err) / peak[m] if peak[m] > 0 else float("nan")
            row["knee_jrf" + tag + "_rms_bw"] = rms([jr[kj_col][idx[i]] - kt[i] for i in pts]) / bw
        qt = [sum(true[m][i] for m in quads) for i in range(len(idx))]
        qe = [sum(mf[m][k] for m in quads) - v for k, v in zip(idx, qt)]
        row["quads_sum_rms_pct"] = 100 * rms(qe) / max(qt) if qt and max(qt) > 0 else float("nan")
        for m in quads:  # peak error: tracked peak - true peak over the cycle, % of the true peak
            tp = peak[m]
            row[m + "_peak_err_pct"] = 100 * (max(abs(mf[m][k]) for k in idx) - tp) / tp if idx and tp > 0 else float("nan")
        qs = [sum(mf[m][k] for m in quads) for k in idx]
        row["quads_sum_peak_err_pct"] = 100 * (max(qs) - max(qt)) / max(qt) if qt and max(qt) > 0 else float("nan")
        row["knee_jrf_true_peak_bw"] = max(abs(v) for v in kt) / bw if kt else float("nan")
        row["goals_met"] = int(max(row[m + "_rms_pct"] for m in quads) <= GOAL_PCT and row["quads_sum_rms_pct"] <= GOAL_PCT
                               and row["knee_jrf_rms_bw"] <= GOAL_BW)
        rows.append(row)
    levels = sorted({r["condition"] for r in rows}, key=lambda c: float(c.split()[0]))
    print("| level | trials | quadriceps RMS, % of peak (RF / VL / VI / VM; sum) | knee JRF RMS, BW (true peak) | goals met |")
    print("|---|---|---|---|---|")
    for c in levels:
        rr = [r for r in rows if r["condition"] == c]
        mean = lambda k: sum(r[k] for r in rr) / len(rr)
        q = [mean(m + "_rms_pct") for m in quads]
        ok = max(q) <= GOAL_PCT and mean("quads_sum_rms_pct") <= GOAL_PCT and mean("knee_jrf_rms_bw") <= GOAL_BW
        print("| %s | %d | %s; %.1f | %.2f (%.2f) | %s |" % (c, len(rr), " / ".join("%.1f" % v for v in q),
              mean("quads_sum_rms_pct"), mean("knee_jrf_rms_bw"), mean("knee_jrf_true_peak_bw"), "yes" if ok else "no"))
    print()
    print("| level | stance: RF / VL / VI / VM, % of peak; knee JRF, BW | flight: RF / VL / VI / VM; knee JRF |")
    print("|---|---|---|")
    for c in levels:
        rr = [r for r in rows if r["condition"] == c]
        mean = lambda k: sum(r[k] for r in rr) / len(rr)
        ph = lambda tag: "%s; %.2f" % (" / ".join("%.1f" % mean(m + tag + "_rms_pct") for m in quads), mean("knee_jrf" + tag + "_rms_bw"))
        print("| %s | %s | %s |" % (c, ph("_stance"), ph("_flight")))
    print()
    print("| hop | RMS, %% of peak (%s; sum) | peak error, %% (same order) | knee JRF RMS, BW (true peak) | goals met |" % " / ".join(quads))
    print("|---|---|---|---|---|")
    key = lambda r: (float(r["condition"].split()[0]), r["trial"])
    for r in sorted(rows, key=key):
        print("| %s | %s; %.1f | %s; %+.1f | %.2f (%.2f) | %s |" % (
            r["trial"], " / ".join("%.1f" % r[m + "_rms_pct"] for m in quads), r["quads_sum_rms_pct"],
            " / ".join("%+.1f" % r[m + "_peak_err_pct"] for m in quads), r["quads_sum_peak_err_pct"],
            r["knee_jrf_rms_bw"], r["knee_jrf_true_peak_bw"], "yes" if r["goals_met"] else "no"))
    met = sum(r["goals_met"] for r in rows)
    print()
    print("%d of %d hops meet the goals (each quadriceps muscle and the sum within %g %% RMS of the true peak, knee JRF within %g BW RMS)."
          % (met, len(rows), GOAL_PCT, GOAL_BW))
    if out_csv:
        with open(out_csv, "w") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()), lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
    return 0


sys.exit(main())
