#!/usr/bin/env python3
"""osim_standing.py: a synthetic lab trial made from an OpenSim model itself, for checking that a
user's model (e.g. Rajagopal et al. 2016's full body) checks, builds and solves
(tests/suites/osim_models.sh, docs/VALIDATION.md "Users' full-body models"). Writes into OUT:

  motion.mot   T s at 100 Hz, degrees: the model standing with knees, hips and ankles slightly
               flexed and both elbows flexing slowly (a sine); every other coordinate at its
               default, coupled coordinates left out (the model's couplers give them)
  grf.mot      vertical ground reaction forces, half the body weight on each foot, applied at the
               points beside the whole-body mass centre (from `hypoload bodykin`) that make the
               standing pose balanced: the data are consistent up to the elbows' small inertial
               forces
  loads.xml    the OpenSim ExternalLoads naming them (calcn_r, calcn_l)
  id.sto       the lab's inverse dynamics of the two (`hypoload id --filter 6`)
  study.study  a tracking study of the trial with the cowburn2024 protocol (all muscles, both
               guesses), mesh MESH, surrogates on SAMPLES poses, exact Hessian, at most ITER iterations

usage: osim_standing.py MODEL.osim OUT HYPOLOAD [T] [MESH] [SAMPLES] [ITER]
"""
import math
import os
import subprocess
import sys


def coordinates(hyp, model):
    """(name, kind, default, range low, range high) of every coordinate, from `hypoload inspect`."""
    out = subprocess.run([hyp, "inspect", model], check=True, capture_output=True, text=True).stdout
    rows, on = [], False
    for line in out.splitlines():
        if line.startswith("coordinates ("):
            on = True
            continue
        if on and (not line.startswith("  ") or line.startswith("  (")):
            break
        if on:
            w = line.replace("[", " ").replace("]", " ").replace(",", " ").split()
            lo, hi = float(w[w.index("range") + 1]), float(w[w.index("range") + 2])
            rows.append((w[0], w[1], float(w[w.index("default") + 1]), lo, hi))
    return rows


def mass(hyp, model):
    out = subprocess.run([hyp, "inspect", model], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        if "total mass" in line:
            return float(line.split("total mass")[1].split()[0])
    raise SystemExit("no total mass in `hypoload inspect %s`" % model)


def write_table(path, title, names, rows, degrees):
    with open(path, "w") as f:
        f.write("%s\nversion=1\nnRows=%d\nnColumns=%d\ninDegrees=%s\nendheader\n" % (
            title, len(rows), len(names), "yes" if degrees else "no"))
        f.write("\t".join(names) + "\n")
        for r in rows:
            f.write("\t".join("%.10g" % v for v in r) + "\n")


def pose(name, default, hi, t):
    """A coordinate's value at t (deg or m): slightly flexed legs, elbows flexing slowly."""
    side = name[-2:]
    if name.startswith("hip_flexion"):
        return 10.0
    if name.startswith("knee_angle"):
        return 15.0 if hi > 15 else -15.0  # Rajagopal flexes positive, gait2392 negative
    if name.startswith("ankle_angle"):
        return 5.0
    if name.startswith("elbow_flex"):
        return 30.0 + 15.0 * math.sin(2 * math.pi * t + (0 if side == "_r" else math.pi))
    return default


def main():
    if len(sys.argv) < 4:
        sys.stderr.write(__doc__)
        return 2
    model, out, hyp = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    T = float(sys.argv[4]) if len(sys.argv) > 4 else 1.0
    mesh = int(sys.argv[5]) if len(sys.argv) > 5 else 10
    samples = int(sys.argv[6]) if len(sys.argv) > 6 else 1000
    iters = int(sys.argv[7]) if len(sys.argv) > 7 else 3000
    os.makedirs(out, exist_ok=True)
    coords = [c for c in coordinates(hyp, model) if c[1] != "coupled"]
    ts = [i / 100.0 for i in range(int(round(T * 100)) + 1)]
    # `inspect` prints rotational defaults in degrees, translational ones in metres
    rows = [[t] + [pose(n, d, hi, t) for n, k, d, lo, hi in coords] for t in ts]
    names = ["time"] + [c[0] for c in coords]
    write_table(os.path.join(out, "motion.mot"), "Coordinates", names, rows, True)
    bk = os.path.join(out, "bodykin.sto")
    subprocess.run([hyp, "bodykin", model, "--coordinates", os.path.join(out, "motion.mot"), "-o", bk], check=True,
                   stdout=subprocess.DEVNULL)
    lines = open(bk).read().splitlines()
    k = lines.index("endheader")
    lab = lines[k + 1].split()
    kin = [[float(x) for x in l.split()] for l in lines[k + 2:] if l.strip()]
    cx, cz = lab.index("center_of_mass_X"), lab.index("center_of_mass_Z")
    half = mass(hyp, model) * 9.80665 / 2
    g = []
    for r in kin:
        g.append([r[0], 0, half, 0, r[cx], 0, r[cz] + 0.1, 0, half, 0, r[cx], 0, r[cz] - 0.1, 0, 0, 0, 0, 0, 0])
    gn = ["time"] + ["%s_force_%s" % (s, c) for s in ("r", "l") for c in ("vx", "vy", "vz", "px", "py", "pz")] + \
         ["%s_t%s" % (s, a) for s in ("r", "l") for a in "xyz"]
    write_table(os.path.join(out, "grf.mot"), "grf", gn, g, False)
    with open(os.path.join(out, "loads.xml"), "w") as f:
        f.write('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">\n'
                '<ExternalLoads name="standing">\n<objects>\n')
        for s in ("r", "l"):
            f.write('<ExternalForce name="%s_foot"><applied_to_body>calcn_%s</applied_to_body>'
                    '<force_expressed_in_body>ground</force_expressed_in_body>'
                    '<point_expressed_in_body>ground</point_expressed_in_body>'
                    '<force_identifier>%s_force_v</force_identifier><point_identifier>%s_force_p</point_identifier>'
                    '<torque_identifier>%s_t</torque_identifier></ExternalForce>\n' % (s, s, s, s, s))
        f.write('</objects>\n<datafile>grf.mot</datafile>\n</ExternalLoads>\n</OpenSimDocument>\n')
    subprocess.run([hyp, "id", model, "--coordinates", os.path.join(out, "motion.mot"), "--loads",
                    os.path.join(out, "loads.xml"), "--filter", "6", "-o", os.path.join(out, "id.sto")], check=True,
                   stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "study.study"), "w") as f:
        f.write('''# standing trial made from the model itself (tests/validation/osim_standing.py)
import "stdlib/protocols/cowburn2024" as paper

subject s {
  mass = %.4f kg
  model = osim("%s")
}

problem standing extends paper.tracking {
  mesh = %d
  solver.hessian = "exact"
  solver.max_iter = %d
}

condition "1 g" {
  gravity = 1 g0
  problem = standing
  window = [%.2f s, %.2f s]
  surrogate.samples = %d
  external_loads = "loads.xml"
  inverse_dynamics = "id.sto"
  trials = motion_files("motion.mot", grf = "grf.mot")
}
''' % (mass(hyp, model), model, mesh, iters, 0.25 * T, 0.75 * T, samples))
    return 0


if __name__ == "__main__":
    sys.exit(main())
