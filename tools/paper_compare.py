#!/usr/bin/env python3
"""paper_compare.py: a finished study side by side with Cowburn et al. 2024's published results.

Reads the study's results.json (what `hypoload run` writes: per gravity level the mean +- SD over
the kept jobs, and the prescription) and prints, in Markdown, per level next to the paper's values
(tools/cowburn2024.py): Table 1 (vertical GRF peak and impulse per hopping cycle), Table 2 (NJM and
vertical JRF, peak and impulse, at hip, knee and ankle), the quadriceps forces per muscle and their
sum, the prescription (repetitions, sets per session), and the paper's trends as pass/fail lines:
  grf_rising     GRF peak rising with gravity (each level's mean above the level below)
  knee_rising    knee JRF peak rising with gravity
  ankle_rising   ankle JRF peak rising with gravity
  knee_ankle     knee JRF peak comparable to the ankle's: ratio in [0.5, 2] at every level (the
                 paper's ratios are 0.95 to 1.55)
  reps_falling   repetitions falling with gravity, a finite number at every level
Levels are matched to the paper's by gravity (within 0.006 g); other conditions are listed with
no paper value and are left out of the trends.

  python3 tools/paper_compare.py RUN_DIR/results.json [--out FILE.md] [--check]

--check exits 1 when a trend fails (0 otherwise); without it the exit status is 0 whenever the
file could be read. A file that is not a hypoload results.json is an error (exit 2) naming it.
  e.g. make paper-compare RUN=studies/hopping_hypogravity.out"""
import json, math, os, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cowburn2024 as paper

JOINTS = ("hip", "knee", "ankle")
QUAD_LABEL = {"recfem": "RF", "vaslat": "VL", "vasint": "VI", "vasmed": "VM", "sum": "sum"}


def die(msg):
    print("paper_compare: " + msg, file=sys.stderr)
    sys.exit(2)


def num(v):
    """A results.json number (finite, or the strings "Infinity"/"NaN" it writes) as a float."""
    if isinstance(v, (int, float)):
        return float(v)
    if v in ("Infinity", "-Infinity", "NaN"):
        return float(v.lower().replace("infinity", "inf"))
    return float("nan")


def stat(d, key):
    s = (d or {}).get(key) or {}
    return num(s.get("mean")), num(s.get("sd")), int(s.get("n") or 0)


def fmt(m, s=None, digits=2):
    if m is None or math.isnan(m):
        return "—"
    if math.isinf(m):
        return "∞"
    f = "%%.%df" % digits
    return (f % m) if s is None or math.isnan(s) else (f + " ± " + f) % (m, s)


def diff(ours, ref):
    """ours - ref in % of |ref|, or a dash."""
    if ours is None or ref is None or math.isnan(ours) or math.isinf(ours) or ref == 0:
        return "—"
    return "%+.0f %%" % (100.0 * (ours - ref) / abs(ref))


def load(path):
    try:
        with open(path) as f:
            r = json.load(f)
    except (OSError, ValueError) as e:
        die("%s: cannot read a results.json: %s" % (path, e))
    if not isinstance(r, dict) or r.get("format") != "hypoload-results":
        die("%s: not a hypoload results.json (its format is not 'hypoload-results')" % path)
    conds = [c for c in r.get("conditions") or [] if isinstance(c, dict)]
    if not conds:
        die("%s: no conditions (nothing was summarised: did the run finish?)" % path)
    for c in conds:
        g = c.get("gravity")
        c["_level"] = paper.level_of(float(g)) if isinstance(g, (int, float)) else None
    conds.sort(key=lambda c: (c.get("gravity") is None, c.get("gravity") or 0))
    return r, conds


def joint(c, name):
    for j in c.get("joints") or []:
        if j.get("joint") == name:
            return j
    return {}


def rising(values):
    return all(b > a for a, b in zip(values, values[1:]))


def trends(conds):
    """(name, passed, sentence) per trend, over the conditions that match a paper level."""
    cs = [c for c in conds if c["_level"] is not None and c.get("n_jobs")]
    names = ", ".join(c["name"] for c in cs)
    out = []
    if len(cs) < 2:
        return [("levels", False, "fewer than two conditions match the paper's levels: no trend can be checked")]

    def series(f):
        return [f(c) for c in cs]

    def show(vs, d=2):
        return " / ".join(fmt(v, None, d) for v in vs)

    grf = series(lambda c: stat(c.get("grf"), "peak")[0])
    out.append(("grf_rising", rising(grf), "GRF peak rising with gravity: %s BW (%s)" % (show(grf), names)))
    for jn in ("knee", "ankle"):
        v = series(lambda c: stat(joint(c, jn), "jrf_peak")[0])
        out.append((jn + "_rising", rising(v), "%s JRF peak rising with gravity: %s BW" % (jn, show(v))))
    kn = series(lambda c: stat(joint(c, "knee"), "jrf_peak")[0])
    an = series(lambda c: stat(joint(c, "ankle"), "jrf_peak")[0])
    ratio = [k / a if a and not math.isnan(k) and not math.isnan(a) else float("nan") for k, a in zip(kn, an)]
    ok = all(0.5 <= q <= 2.0 for q in ratio)
    out.append(("knee_ankle", ok, "knee JRF peak comparable to the ankle's (ratio in [0.5, 2]): %s (paper 1.55 / 1.37 / 0.95 / 0.98 / 1.18)"
                % show(ratio)))
    reps = series(lambda c: num(((c.get("prescription") or {}).get("reps_mean"))) if c.get("prescription") else float("nan"))
    bad = [c["name"] for c, v in zip(cs, reps) if math.isnan(v) or math.isinf(v)]
    ok = not bad and all(b < a for a, b in zip(reps, reps[1:]))
    why = "; no finite number at %s" % ", ".join(bad) if bad else ""
    out.append(("reps_falling", ok, "repetitions falling with gravity: %s%s" % (show(reps, 0), why)))
    return out


def main():
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        print("usage: paper_compare.py RESULTS.json [--out FILE.md] [--check]", file=sys.stderr)
        return 2
    path = args[0]
    out = args[args.index("--out") + 1] if "--out" in args[:-1] else None
    check = "--check" in args
    r, conds = load(path)
    L = []
    p = L.append
    p("## Comparison with Cowburn et al. 2024 (%s)" % r.get("study", "?"))
    p("")
    p("From `%s`: mean ± SD over each level's kept jobs (n), against the paper's mean ± SD over its "
      "participant's five hops (Cowburn et al. 2024, Front. Physiol. 15:1329765); Δ = ours − paper in %% of the paper's value." % path)
    p("")
    p("### Table 1: vertical GRF per hopping cycle")
    p("")
    p("| level | n | peak, BW | paper | Δ | impulse, BW s | paper | Δ |")
    p("|---|---|---|---|---|---|---|---|")
    for c in conds:
        pk, ps, n = stat(c.get("grf"), "peak")
        im, isd, _ = stat(c.get("grf"), "impulse")
        t = paper.TABLE1.get(c["_level"])
        p("| %s | %d | %s | %s | %s | %s | %s | %s |" % (
            c["name"], n, fmt(pk, ps), fmt(t[0], t[1]) if t else "—", diff(pk, t[0] if t else None),
            fmt(im, isd, 3), fmt(t[2], t[3]) if t else "—", diff(im, t[2] if t else None)))
    p("")
    p("### Table 2: net joint moments (N m/kg; impulse N m s/kg) and vertical joint reactions (BW; BW s)")
    p("")
    p("| level | joint | NJM peak | paper | NJM impulse | paper | JRF peak | paper | Δ | JRF impulse | paper | Δ |")
    p("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for c in conds:
        t = paper.TABLE2.get(c["_level"]) or {}
        for jn in JOINTS:
            j = joint(c, jn)
            v = [stat(j, k) for k in ("njm_peak", "njm_impulse", "jrf_peak", "jrf_impulse")]
            q = t.get(jn)
            ref = (lambda i: fmt(q[2 * i], q[2 * i + 1])) if q else (lambda i: "—")
            p("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                c["name"], jn, fmt(v[0][0], v[0][1]), ref(0), fmt(v[1][0], v[1][1], 3), ref(1),
                fmt(v[2][0], v[2][1]), ref(2), diff(v[2][0], q[4] if q else None),
                fmt(v[3][0], v[3][1], 3), ref(3), diff(v[3][0], q[6] if q else None)))
    p("")
    p("NJM impulses: " + paper.NJM_IMPULSE_NOTE + ".")
    p("")
    p("### Quadriceps: peak force per muscle (N)")
    p("")
    names = [q.get("muscle") for q in (conds[0].get("quadriceps") or [])]
    label = lambda m: "%s (%s)" % (QUAD_LABEL.get(m.rsplit("_", 1)[0], m), m) if m != "sum" else "sum"
    p("| level | " + " | ".join(label(m) for m in names) + " |")
    p("|---|" + "---|" * len(names))
    for c in conds:
        qs = {q.get("muscle"): q for q in c.get("quadriceps") or []}
        p("| %s | %s |" % (c["name"], " | ".join(fmt(*stat(qs.get(m), "peak")[:2], digits=0) for m in names)))
    p("")
    p("The paper shows these forces as curves, not as numbers: there is no published value to set beside them here.")
    p("")
    p("### Prescription: repetitions for a 3.37 % quadriceps gain and sets per session")
    p("")
    p("| level | repetitions | paper | Δ | sets per session | paper | status |")
    p("|---|---|---|---|---|---|---|")
    for c in conds:
        rx = c.get("prescription") or {}
        lv = c["_level"]
        rm, rs = num(rx.get("reps_mean")), num(rx.get("reps_sd"))
        sets = rx.get("sets_per_session")
        sets_s = str(sets) if isinstance(sets, int) and sets >= 0 else "—"
        pr = paper.REPS.get(lv)
        p("| %s | %s | %s | %s | %s | %s | %s |" % (
            c["name"], fmt(rm, rs, 0) if rx else "—", fmt(pr[0], pr[1], 0) if pr else "—", diff(rm, pr[0] if pr else None),
            sets_s, paper.SETS.get(lv, "—"), "feasible" if rx.get("feasible") else (rx.get("status") or "no prescription")))
    p("")
    p("### The paper's trends")
    p("")
    tr = trends(conds)
    for name, ok, text in tr:
        p("- %s %s: %s" % ("PASS" if ok else "FAIL", name, text))
    nfail = sum(1 for _, ok, _ in tr if not ok)
    p("")
    p("%d of %d trends hold." % (len(tr) - nfail, len(tr)))
    text = "\n".join(L) + "\n"
    sys.stdout.write(text)
    if out:
        with open(out, "w") as f:
            f.write(text)
    return 1 if check and nfail else 0


sys.exit(main())
