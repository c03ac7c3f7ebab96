#!/usr/bin/env python3
"""sto_compare.py OURS.sto REF.sto [t0 t1] [--tol X] : RMS and max difference per common column.
Rows of OURS are compared with REF linearly interpolated at OURS' times (inside REF's span and
[t0, t1]). Exit 1 when any column's max difference exceeds --tol."""
import sys

def read(path):
    with open(path) as f:
        lines = f.read().replace('\r', '').split('\n')
    i = next(k for k, l in enumerate(lines) if l.strip().lower().startswith('endheader'))
    names = lines[i + 1].split()
    rows = [list(map(float, l.split())) for l in lines[i + 2:] if l.strip()]
    return names, rows

def interp(rows, c, t):
    lo, hi = 0, len(rows) - 1
    if t <= rows[0][0]: return rows[0][c]
    if t >= rows[-1][0]: return rows[-1][c]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if rows[mid][0] <= t: lo = mid
        else: hi = mid
    w = (t - rows[lo][0]) / (rows[hi][0] - rows[lo][0])
    return (1 - w) * rows[lo][c] + w * rows[hi][c]

args = [a for a in sys.argv[1:]]
tol = None
if '--tol' in args:
    k = args.index('--tol'); tol = float(args[k + 1]); del args[k:k + 2]
ours, ref = read(args[0]), read(args[1])
t0 = float(args[2]) if len(args) > 2 else -1e30
t1 = float(args[3]) if len(args) > 3 else 1e30
bad = 0
for c, name in enumerate(ours[0]):
    if c == 0 or name not in ref[0]: continue
    rc = ref[0].index(name)
    d = [r[c] - interp(ref[1], rc, r[0]) for r in ours[1]
         if t0 <= r[0] <= t1 and ref[1][0][0] - 1e-6 <= r[0] <= ref[1][-1][0] + 1e-6]
    rms = (sum(x * x for x in d) / len(d)) ** 0.5
    mx = max(abs(x) for x in d)
    print(f"{name:28s} rms {rms:.2e} max {mx:.2e} ({len(d)} rows)")
    if tol is not None and mx > tol: bad = 1
sys.exit(bad)
