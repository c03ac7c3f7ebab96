#!/usr/bin/env python3
"""checks_table.py OUT_DIR...: the credibility checks of every job of `hypoload run` output
folders as Markdown tables, one per condition (docs/RESULTS.md "What each check found on the
default study"). Reads each OUT_DIR/cache/*/job_result.json, so that a run that was stopped
shows the jobs it finished; the kept job of a trial is its converged guess with the lowest cost
(the cowburn2024 protocol's keep = "lowest_cost")."""
import glob, json, os, re, sys

jobs = []
for out in sys.argv[1:]:
    for f in glob.glob(os.path.join(out, "cache", "*", "job_result.json")):
        jobs.append(json.load(open(f))["jobs"][0])
def lvl(c):
    return float(c.split()[0])
jobs.sort(key=lambda j: (lvl(j["condition"]), j["trial"], j["guess"]))
def pct(v):
    return "–" if v is None else "%+.1f" % (100 * v)
def bounds(k):
    b = [x for x in k.get("bounds", []) if x["warn"]]
    cen = [x for x in b if "centre" in x["name"]]
    rest = [x for x in b if "centre" not in x["name"]]
    s = ["%s %s%s" % (x["name"].replace("contact ", ""), x["where"], (" (%d pts, %.3f-%.3f s)" % (x["count"], x["t0"], x["t1"])) if x["count"] else " (%.4g)" % x["value"]) for x in rest]
    if cen: s.append("%d sphere centre coordinates" % len(cen))
    return "; ".join(s) or "none"
# a job's own record says kept = converged: the choice between the guesses is made here
best = {}
for j in jobs:
    if j["status"] != "converged": continue
    key = (j["condition"], j["trial"])
    if key not in best or j["cost"] < best[key]["cost"]: best[key] = j
nguess = max([sum(1 for k in jobs if k["condition"] == j["condition"] and k["trial"] == j["trial"]) for j in jobs] or [0])
for j in jobs:
    j["kept"] = best.get((j["condition"], j["trial"])) is j
    # a trial whose other guess has not run (a stopped run): its choice may still change
    j["partial"] = sum(1 for k in jobs if k["condition"] == j["condition"] and k["trial"] == j["trial"]) < nguess
conds = []
for j in jobs:
    if j["condition"] not in conds: conds.append(j["condition"])
summary = {}
for c in conds:
    print("\n**%s**\n" % c)
    print("| trial | guess | kept | light | 2N: knee JRF peak, impulse, quad peak, reps (%) | assumed bounds active | worst row (scaled) | re-integration: rad, m, relative |")
    print("|---|---|---|---|---|---|---|---|")
    for j in jobs:
        if j["condition"] != c: continue
        k = j.get("checks") or {}
        mesh = k.get("mesh", [])
        if any(m["value"] is None for m in mesh):
            it = re.search(r"IPOPT status (-?\d+)", mesh[0]["name"])
            ms = "not converged (IPOPT %s)" % (it.group(1) if it else "?")
        elif mesh:
            d = {m["name"]: m["value"] for m in mesh}
            ms = ", ".join(pct(d.get(n)) for n in ["knee JRF peak", "knee JRF impulse", "quadriceps peak", "repetitions"])
        else:
            ms = "not run"
        rows = k.get("rows", [])
        rs = "%s, interval %d: %.1e" % (rows[0]["name"], rows[0]["interval"], rows[0]["value"]) if rows else "–"
        ig = k.get("integration", [])
        def mx(w):
            v = [x["value"] for x in ig if x["where"] == w and x["value"] is not None]
            return "%.0e" % max(v) if v else "–"
        print("| %s | %s | %s | %s | %s | %s | %s | %s, %s, %s |" % (j["trial"].replace("hop_", ""), j["guess"].replace("data_informed", "data"),
              ("yes" if j.get("kept") else "no") + (" (other guess not run)" if j["partial"] else ""), k.get("light", "–"), ms, bounds(k), rs, mx("rad"), mx("m"), mx("")))
