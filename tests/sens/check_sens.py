#!/usr/bin/env python3
"""check_sens.py OUT: checks the sensitivity outputs of `hypoload run tests/sens/hopping_sens.study
--out OUT` (tests/suites/sensitivity.sh): per job the re-solves' findings and curves, per level the
band over the assumptions, and the prescription table, CSV and figure of the report.

The prescription is anchored on the 1 g hop (docs/ADAPTATION.md): under the wisdom2015 law every
level's repetitions are 252 * S_1g / S_level with S = integral of (F - F0)+ over the hop's window
(one hop per level here). So each band entry can be checked against that closed form computed
here from the curves in results.json, for the threshold changes (F0 moved, the nominal curves) and
for the strength changes (the re-solves' curves, series group "sensitivity")."""
import json
import math
import sys

out = sys.argv[1]
fails = []


def fail(msg):
    fails.append(msg)
    print("FAIL: " + msg)


def ok(msg):
    print("ok: " + msg)


r = json.load(open(out + "/results.json"))
f0 = r["adaptation"]["threshold"]
jobs = {j["condition"]: j for j in r["jobs"] if j.get("kept")}
conds = {c["name"]: c for c in r["conditions"]}


def num(x):
    return math.inf if x == "Infinity" else -math.inf if x == "-Infinity" else float("nan") if x is None else x


def column(job, group, name):
    for c in job["series"]["columns"]:
        if c["group"] == group and c["name"] == name:
            return c["values"]
    return None


def stimulus(t, f, a, b, thr):
    """Exact integral of (f - thr)+ over [a, b] of the piecewise-linear curve."""
    s = 0.0
    for i in range(len(t) - 1):
        ta, tb = t[i], t[i + 1]
        lo, hi = max(ta, a), min(tb, b)
        if hi <= lo:
            continue
        fa = f[i] + (f[i + 1] - f[i]) * (lo - ta) / (tb - ta) - thr
        fb = f[i] + (f[i + 1] - f[i]) * (hi - ta) / (tb - ta) - thr
        h = hi - lo
        if fa >= 0 and fb >= 0:
            s += 0.5 * (fa + fb) * h
        elif fa > 0 or fb > 0:
            p = max(fa, fb)
            s += 0.5 * p * h * p / (abs(fa) + abs(fb))
    return s


def S(job, group, name, thr):
    f = column(job, group, name)
    return stimulus(job["series"]["time"], f, job["window"][0], job["window"][1], thr) if f else None


# ---- per job: every converged job re-solved at -10 % and +10 % of F_M0 ------------------------
for cname, j in sorted(jobs.items()):
    ch = j.get("checks", {})
    found = {(x["name"], x["where"]) for x in ch.get("sensitivity", [])}
    for lab in ("max_isometric_force -10%", "max_isometric_force +10%"):
        for out_name in ("knee JRF peak", "knee JRF impulse", "quadriceps peak", "stimulus"):
            if (out_name, lab) not in found:
                fail("%s: no finding '%s' under %s" % (cname, out_name, lab))
        if column(j, "sensitivity", lab) is None:
            fail("%s: no re-solve curve '%s'" % (cname, lab))
    for x in ch.get("sensitivity", []):
        if x["name"] == "re-solve":
            fail("%s: the re-solve %s did not converge" % (cname, x["where"]))
            continue
        t0, t1, v = num(x["t0"]), num(x["t1"]), num(x["value"])
        want = (t1 - t0) / max(abs(t0), 1e-12)
        if not abs(v - want) <= 1e-9 * max(1, abs(want)):
            fail("%s: %s %s: change %r is not (perturbed - nominal) / nominal = %r" % (cname, x["name"], x["where"], v, want))
        if x["name"] == "knee JRF peak":
            nominal = [jj["jrf_peak"] for jj in j["joints"] if jj["joint"] == "knee"][0]
            if abs(t0 - nominal) > 1e-9 * abs(nominal):
                fail("%s: the finding's nominal knee JRF peak %r is not the job's %r" % (cname, t0, nominal))
        if x["name"] != "stimulus" and not abs(v) < 0.5:
            fail("%s: %s moves by %.0f %% under %s (a 10 %% change of F_M0)" % (cname, x["name"], 100 * v, x["where"]))
    if not (num(ch.get("sensitivity_seconds")) > 0):
        fail("%s: no sensitivity_seconds" % cname)
    # the re-solves' curves are those of their solutions: the stimulus finding is their S
    for x in ch.get("sensitivity", []):
        if x["name"] == "stimulus":
            s = S(j, "sensitivity", x["where"], f0)
            if s is not None and abs(s - num(x["t1"])) > 1e-9 + 1e-9 * abs(s):
                fail("%s: stimulus of the curve %s is %r, the finding says %r" % (cname, x["where"], s, x["t1"]))
if not fails:
    ok("every job re-solved at -10 %% and +10 %% of F_M0: four findings each, curves kept (%s)" % ", ".join(sorted(jobs)))

# ---- per level: the band, against the closed form of the anchored law ---------------------------
one_g = jobs["1 g"]
nfail = len(fails)
for cname, c in sorted(conds.items()):
    rx, b = c.get("prescription"), c.get("sensitivity")
    if not rx or not b:
        fail("%s: no prescription or no band" % cname)
        continue
    nominal = num(rx["reps_mean"])
    lo, hi = num(b["reps_low"]), num(b["reps_high"])
    if not (lo <= nominal <= hi):
        fail("%s: the band %r-%r does not contain the prescription %r" % (cname, lo, hi, nominal))
    labels = sorted(t["assumption"] for t in b["tried"])
    want = sorted(["max_isometric_force -10%", "max_isometric_force +10%", "threshold -50%", "threshold +50%"])
    if labels != want:
        fail("%s: tried %s, expected %s" % (cname, labels, want))
    reps = [num(t["reps"]) for t in b["tried"]] + [nominal]
    if lo != min(reps) or hi != max(reps):
        fail("%s: band %r-%r is not the range of the tried %r" % (cname, lo, hi, reps))
    for t in b["tried"]:
        lab, got = t["assumption"], num(t["reps"])
        if lab.startswith("threshold"):
            thr = f0 * (1 + t["change"])
            s_lvl, s_1g = S(jobs[cname], "adapt", "quadriceps_normalised", thr), S(one_g, "adapt", "quadriceps_normalised", thr)
        else:
            s_lvl, s_1g = S(jobs[cname], "sensitivity", lab, f0), S(one_g, "sensitivity", lab, f0)
        expect = 252 * s_1g / s_lvl if s_lvl > 0 else math.inf
        if math.isinf(expect) or math.isinf(got):
            if expect != got:
                fail("%s, %s: %r repetitions, the closed form gives %r" % (cname, lab, got, expect))
        elif abs(got - expect) > 1e-3 * expect:
            fail("%s, %s: %r repetitions, the closed form 252 S_1g / S = %r" % (cname, lab, got, expect))
        print("   %-6s %-26s reps %-12s closed form %s" % (cname, lab, "%.1f" % got, "%.1f" % expect))
    # sets per session follow the paper's rule on each end (3 sessions of sets of 12)
    for t in b["tried"]:
        if math.isfinite(num(t["reps"])):
            want_sets = max(1, math.ceil(num(t["reps"]) / 36 * (1 - 1e-4)))
            if t["sets"] != want_sets:
                fail("%s, %s: %d sets for %.1f reps, the rule gives %d" % (cname, t["assumption"], t["sets"], num(t["reps"]), want_sets))
        elif t["sets"] != -1:
            fail("%s, %s: sets %r for no growth" % (cname, t["assumption"], t["sets"]))
# physics of the threshold: at 1 g the count is anchored (252 whatever F0); at 0.5 g a lower F0 gives
# the hop a stimulus (its peak is below 0.2 of 1RM), a higher one none
half = {t["assumption"]: num(t["reps"]) for t in conds["0.5 g"]["sensitivity"]["tried"]}
if not (math.isfinite(half["threshold -50%"]) and math.isinf(half["threshold +50%"])):
    fail("0.5 g: threshold -50 %% should give finite repetitions and +50 %% none: %r" % half)
for t in conds["1 g"]["sensitivity"]["tried"]:
    if abs(num(t["reps"]) - 252) > 0.05:
        fail("1 g: %s gives %r repetitions; the anchored count is 252" % (t["assumption"], t["reps"]))
if conds["0.5 g"]["sensitivity"]["dominant"] != "threshold":
    fail("0.5 g: dominated by %r, expected the threshold" % conds["0.5 g"]["sensitivity"]["dominant"])
if len(fails) == nfail:
    ok("bands contain the prescription and match 252 S_1g / S for every assumption tried")

# ---- the report: table columns, CSV, figure ------------------------------------------------------
nfail = len(fails)
csv = open(out + "/report/prescription.csv").read().splitlines()
head = csv[0].split(",")
for col in ("reps_assumed_low", "reps_assumed_high", "sets_assumed_low", "sets_assumed_high", "dominant"):
    if col not in head:
        fail("prescription.csv has no column %s: %s" % (col, csv[0]))
md = open(out + "/report/prescription.md").read()
if "band over the assumptions" not in md or "dominated by threshold" not in md:
    fail("prescription.md: no band over the assumptions naming the threshold:\n" + md)
png = open(out + "/report/figures/prescription.png", "rb").read()
if png[:8] != b"\x89PNG\r\n\x1a\n" or len(png) < 2000:
    fail("figures/prescription.png is not a non-empty PNG (%d bytes)" % len(png))
svg = open(out + "/report/figures/prescription.svg").read()
if "<svg" not in svg or svg.count("<path") < 10:
    fail("figures/prescription.svg has too few paths (%d)" % svg.count("<path"))
html = open(out + "/report/report.html").read()
if 'id="fig-prescription"' not in html:
    fail("report.html does not show the prescription figure")
if len(fails) == nfail:
    ok("report: prescription table and CSV with the band, figures/prescription.png and .svg, in report.html")
sys.exit(1 if fails else 0)
