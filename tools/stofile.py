"""stofile.py: the OpenSim .sto/.mot reader shared by hypoload's Python checks and tools
(tests/golden/*.py, tools/twin_from_run.py).

  read_sto(path)        {column name: [values]}, columns in file order ("time" first)
  interp(t, ts, ys)     linear interpolation of ys(ts) at t; ValueError outside [ts[0], ts[-1]]"""


def read_sto(path):
    with open(path) as f:
        lines = f.read().splitlines()
    i = next(k for k, l in enumerate(lines) if l.strip() == "endheader")
    names = lines[i + 1].split("\t")
    rows = [[float(x) for x in l.split("\t")] for l in lines[i + 2:] if l.strip()]
    return {n: [r[c] for r in rows] for c, n in enumerate(names)}


def interp(t, ts, ys):
    for k in range(len(ts) - 1):
        if ts[k] <= t <= ts[k + 1]:
            w = (t - ts[k]) / (ts[k + 1] - ts[k]) if ts[k + 1] > ts[k] else 0.0
            return ys[k] + w * (ys[k + 1] - ys[k])
    raise ValueError("time %g outside the series [%g, %g]" % (t, ts[0], ts[-1]))
