#!/usr/bin/env python3
"""synth_table1.py: the synthetic participant's vertical GRF peaks and impulses, contact times and
hop frequencies per gravity level (mean +- SD over its hops, from synth_summary.csv files) next
to the paper's Table 1 and reported contact times / frequencies (FORMULATION.md section 9).

  python3 tools/synth_table1.py studies/hopping_hypogravity/data/synth_summary*.csv"""
import csv, statistics, sys

PAPER = {  # level: (peak BW, sd, impulse BW s, sd, contact s, sd, frequency Hz, sd)
    0.17: (0.67, 0.06, 0.09, 0.01, 0.29, 0.02, 1.88, 0.08),
    0.25: (0.97, 0.04, 0.13, 0.01, 0.27, 0.02, 2.33, 0.14),
    0.37: (1.37, 0.08, 0.20, 0.01, 0.28, 0.01, 2.03, 0.04),
    0.50: (1.48, 0.05, 0.24, 0.01, 0.32, 0.02, 2.16, 0.08),
    1.00: (2.76, 0.15, 0.57, 0.00, 0.34, 0.01, 1.85, 0.01),
}
rows = {}
for path in sys.argv[1:]:
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["status"] != "converged":
                continue
            rows.setdefault(round(float(r["level"]), 2), {})[r["trial"]] = r


def ms(v):
    return (statistics.mean(v), statistics.stdev(v) if len(v) > 1 else 0.0)


print("| level | hops | GRF peak (BW) synthetic | paper | impulse (BW s) synthetic | paper | contact (s) synthetic | paper | frequency (Hz) synthetic | paper |")
print("|---|---|---|---|---|---|---|---|---|---|")
for lv in sorted(rows):
    rs = list(rows[lv].values())
    p = PAPER.get(lv)
    cells = []
    for k, i in (("peak_grf_bw", 0), ("impulse_bw_s", 2), ("contact_s", 4), ("frequency_hz", 6)):
        m, s = ms([float(r[k]) for r in rs])
        cells.append("%.2f ± %.2f" % (m, s) if k != "impulse_bw_s" else "%.3f ± %.3f" % (m, s))
        cells.append("%.2f ± %.2f" % (p[i], p[i + 1]) if p else "—")
    print("| %.2f g | %d | %s |" % (lv, len(rs), " | ".join(cells)))
