#!/usr/bin/env python3
"""golden_hopping.py: key numbers of a `hypoload synth` output directory against the committed
expected values (tests/golden/hopping_expected.csv), within stated tolerances.

  golden_hopping.py OUT_DIR EXPECTED.csv            compare (exit 1 on any miss)
  golden_hopping.py OUT_DIR EXPECTED.csv --write    regenerate the expected file

Per trial: contact time, hop frequency, peak vertical GRF and its impulse over the cycle (from
synth_summary.csv), peak tendon force of the four quadriceps, soleus and medial gastrocnemius,
peak vertical knee joint reaction (compression, BW) and peak knee flexion (from the truth file),
the lab ID's knee extension moment peak (from the ID file, away from the record's ends),
and the lab files' shape (rows, columns). Tolerances are in the expected file (abs or rel).
Also checked on every trial: the vertical GRF is never below -1 N and stays under 15 N over the
flight phase (the synthetic hop's force and foot kinematics agree, docs/SYNTH.md)."""
import csv, math, os, sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir, "tools"))
from stofile import read_sto  # noqa: E402

BW = 79.9 * 9.81
MUSCLES = ["recfem_r", "vaslat_r", "vasint_r", "vasmed_r", "soleus_r", "gasmed_r"]
# contact time: intervals with GRF > 20 N, so it moves in steps of the reduced study's 25 ms
# mesh; with the contact spheres the touchdown is the solver's, one interval either way is allowed
TOL = {"contact_s": ("abs", 0.03), "frequency_hz": ("abs", 0.03), "peak_grf_bw": ("rel", 0.03),
       "impulse_bw_s": ("rel", 0.02), "force": ("rel", 0.10), "knee_jrf_bw": ("rel", 0.08),
       "knee_flexion_deg": ("abs", 2.0), "id_knee": ("rel", 0.08), "rows": ("abs", 0), "columns": ("abs", 0)}


CHECKS = []  # (trial, what, passed): properties that hold whatever the solver's last digits


def metrics(out):
    got = {}
    with open(os.path.join(out, "synth_summary.csv")) as f:
        for r in csv.DictReader(f):
            t = r["trial"]
            for k in ("contact_s", "frequency_hz", "peak_grf_bw", "impulse_bw_s"):
                got[(t, k)] = float(r[k])
            # the periodic hop (docs/SYNTH.md): x(T) = x(0), so the vertical impulse per cycle
            # carries the emulated weight, level BW T, to the discretisation (1 %)
            if "impulse_ratio" in r:
                ratio, per = float(r["impulse_ratio"]), float(r["periodic_err"])
                CHECKS.append((t, "impulse / (level BW T) = %.4f within 1 %%" % ratio, abs(ratio - 1) <= 0.01))
                CHECKS.append((t, "periodic: largest |x(T) - x(0)| = %.3g" % per, per <= 1e-6))
            tr = read_sto(os.path.join(out, t + "_truth.sto"))
            for m in MUSCLES:
                got[(t, "force." + m)] = max(tr[m + ".tendon_force"])
            got[(t, "knee_jrf_bw")] = max(-v for v in tr["knee_r.reaction_fy"]) / BW
            got[(t, "knee_flexion_deg")] = max(tr["knee_angle_r"]) * 180 / math.pi
            # physical consistency (contact spheres, prescribed flight): the ground does not pull
            # (the smooth Hunt-Crossley force's tanh switch on the penetration rate, FORMULATION.md
            # section 3 step 7, lets a sphere leaving faster than 1/(1.5 c) carry a fraction of a
            # newton below 0: 1 N is 0.13 % of body weight), and in flight, with heel and toe at
            # least 5 mm above it, the smooth contact carries a few newtons at most (under the
            # 20 N event threshold)
            fy = tr["grf_vy"]
            CHECKS.append((t, "ground does not pull (min vertical GRF %.3g N >= -1 N)" % min(fy), min(fy) >= -1))
            flight = sum(1 for v in fy if abs(v) < 15) / len(fy)
            CHECKS.append((t, "vertical GRF under 15 N in flight (%.0f %% of mesh points)" % (100 * flight), flight >= 0.2))
            # the lab's inverse dynamics (the noisy files through the 6 Hz pipeline): its knee
            # extension peak away from the record's ends (the filter's edge effects)
            lab = read_sto(os.path.join(out, t + "_id.sto"))
            inner = [v for tt, v in zip(lab["time"], lab["knee_angle_r_moment"]) if tr["time"][0] + 0.1 <= tt <= tr["time"][-1] - 0.1]
            got[(t, "id_knee_extension_peak")] = -min(inner)
            for suffix in (".mot", "_grf.mot", "_bwss.sto", "_id.sto"):
                f = read_sto(os.path.join(out, t + suffix))
                got[(t, "rows" + suffix)] = len(f["time"])
                got[(t, "columns" + suffix)] = len(f)
    return got


def tol_of(key):
    for k, v in TOL.items():
        if key.startswith(k):
            return v
    raise KeyError(key)


def main():
    out, exp = sys.argv[1], sys.argv[2]
    got = metrics(out)
    if "--write" in sys.argv:
        with open(exp, "w") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["trial", "quantity", "value", "tolerance_kind", "tolerance"])
            for (t, k), v in sorted(got.items()):
                kind, tol = tol_of(k)
                w.writerow([t, k, "%.6g" % v, kind, tol])
        print("wrote %s (%d values)" % (exp, len(got)))
        return 0
    bad = 0
    with open(exp) as f:
        for r in csv.DictReader(f):
            key = (r["trial"], r["quantity"])
            want, tol = float(r["value"]), float(r["tolerance"])
            lim = tol if r["tolerance_kind"] == "abs" else tol * abs(want)
            have = got.get(key)
            ok = have is not None and abs(have - want) <= lim + 1e-12
            bad += not ok
            print("%s: %s %s = %s (expected %s +- %.3g)" % ("ok" if ok else "FAIL", key[0], key[1],
                  "missing" if have is None else "%.6g" % have, r["value"], lim))
    for t, what, ok in CHECKS:
        bad += not ok
        print("%s: %s %s" % ("ok" if ok else "FAIL", t, what))
    return 1 if bad else 0


sys.exit(main())
