#!/usr/bin/env python3
"""compare_csv.py EXPECTED ACTUAL [RELTOL [ABSTOL]]: the two CSV tables must have the same
header and shape; numeric cells agree within |a - e| <= ABSTOL + RELTOL |e|, other cells are
equal. Prints each difference; exit 0 when there is none."""
import csv
import math
import sys


def num(s):
    try:
        return float(s)
    except ValueError:
        return None


def main():
    exp_path, act_path = sys.argv[1], sys.argv[2]
    rel = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-9
    ab = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-12
    with open(exp_path, newline="") as f:
        exp = list(csv.reader(f))
    with open(act_path, newline="") as f:
        act = list(csv.reader(f))
    bad = 0
    if not exp or not act or exp[0] != act[0]:
        print("%s: header differs:\n  expected %s\n  found    %s" % (act_path, exp[0] if exp else None, act[0] if act else None))
        return 1
    if len(exp) != len(act):
        print("%s: %d rows, expected %d" % (act_path, len(act) - 1, len(exp) - 1))
        return 1
    for i, (er, ar) in enumerate(zip(exp[1:], act[1:]), start=2):
        if len(er) != len(ar):
            print("%s:%d: %d cells, expected %d" % (act_path, i, len(ar), len(er)))
            bad += 1
            continue
        for name, e, a in zip(exp[0], er, ar):
            ev, av = num(e), num(a)
            if ev is not None and av is not None:
                if not (abs(av - ev) <= ab + rel * abs(ev)) and not (math.isnan(ev) and math.isnan(av)):
                    print("%s:%d: %s = %s, expected %s" % (act_path, i, name, a, e))
                    bad += 1
            elif e != a:
                print("%s:%d: %s = '%s', expected '%s'" % (act_path, i, name, a, e))
                bad += 1
    return 1 if bad else 0


sys.exit(main())
