#!/usr/bin/env python3
"""gen_fullbody3d.py: writes stdlib/models/fullbody3d.osim, hypoload's bundled 3-D full-body model.

37 coordinates (pelvis 6; per leg hip 3, knee 1, ankle 1, subtalar 1, mtp 1; lumbar 3; per arm
shoulder 3, elbow 1, forearm 1, wrist 2), 80 leg muscles (40 per leg, Rajagopal-style names that
hypoload's Handsfield strength scaling knows), 23 CoordinateActuators (pelvis, lumbar, arms) and
the paper's six contact spheres per foot as markers contact_sphere<i>_<side>, scaled to the
paper's participant (1.82 m, 79.9 kg). docs/MODELS.md lists every source.

Legs, pelvis and trunk joints and all muscle geometry come from OpenSim's gait2392 model (Delp et
al. 1990; Anderson & Pandy 1999, 2001; Yamaguchi & Zajac 1989; CC BY 3.0, credits kept in the
output), which this script READS from the file given as SOURCE: opensim-models
Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim (the generic gait2392_simbody.osim, renamed
in 2015; blob ffea70cc199fdba6ae4703deab6ac3430bf6fb8e) or another gait2392-family model in the
OpenSim 4.0 layout (a scaled subject). Segment masses, inertias and the arms come from published
anthropometry (de Leva 1996 and others, cited below). Python 3 standard library only;
deterministic output. Run from the project root:

    python3 tools/gen_fullbody3d.py SOURCE.osim [-o stdlib/models/fullbody3d.osim] [-v]
"""
import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# shared with the planar model: subject, de Leva's table, shoulder width, contact layout, writer
from gen_hopper2d import (DELEVA, DELEVA_STATURE, HEIGHT, MASS, SHOULDER_WIDTH_PER_H, SPHERES,  # noqa: E402
                          SPHERE_RADIUS, W, num, vadd, vec, vscale, write_coord, write_frame,
                          write_function, write_muscle)

# ---------------------------------------------------------------------------------------------
# Published numbers used here besides de Leva's table (gen_hopper2d.DELEVA)
# ---------------------------------------------------------------------------------------------
# gait2392's generic subject is 1.80 m (OpenSim gait2392 documentation); the foot, which has no
# length measurable in the source without markers, is scaled by the stature ratio (--source-stature
# for another source).
SRC_STATURE = 1.80
# Drillis R, Contini R (1966), tabulated in Winter DA (2009) Biomechanics and Motor Control of
# Human Movement, 4th ed., Fig. 4.1: acromion (shoulder) height 0.818 H.
ACROMION_HEIGHT_PER_H = 0.818
# Rab G, Petuskey K, Bagley A (2002) A method for determination of upper extremity kinematics.
# Gait Posture 15:113-119: glenohumeral joint centre 17 % of the biacromial distance below the
# acromion.
SJC_BELOW_ACROMION_PER_BIACROMIAL = 0.17
# Range of motion, American Academy of Orthopaedic Surgeons (1965) Joint Motion: Method of
# Measuring and Recording (normal values). Arms: shoulder flexion 180, extension 60, abduction 180,
# adduction 75 (across the body), internal rotation 70, external 90; elbow flexion 150; forearm
# pronation 80 + supination 80 (from the supinated anatomical position: 0..160); wrist flexion
# 80, extension 70, radial deviation 20, ulnar 30 (deg).
D = math.radians
ARM_COORDS = [  # (name, axis of the right arm, range in rad); the left arm mirrors x and y axes
    ("arm_flex", (0, 0, 1), (D(-60), D(180))),     # flexion +
    ("arm_add", (1, 0, 0), (D(-180), D(75))),      # adduction +
    ("arm_rot", (0, 1, 0), (D(-90), D(70))),       # internal rotation +
]
ELBOW_RANGE = (0.0, D(150))                        # flexion +, about z
PRO_SUP_RANGE = (0.0, D(160))                      # pronation +, 0 = anatomical (palms forward)
WRIST_COORDS = [
    ("wrist_flex", (0, 0, 1), (D(-70), D(80))),    # flexion +
    ("wrist_dev", (1, 0, 0), (D(-20), D(30))),     # ulnar deviation +
]
# Legs (same source; gait2392's own ranges are +-120 deg at the hip and +-90 deg at ankle,
# subtalar and mtp): hip flexion 120, extension 30, abduction 45, adduction 30, internal and
# external rotation 45; knee flexion 135 (120 kept, gait2392's spline range, and 10 of
# hyperextension); ankle dorsiflexion 20, plantarflexion 50; foot inversion 35, eversion 15
# (subtalar_angle, inversion +); great-toe MTP extension 70, flexion 45 (mtp_angle, extension +).
LEG_RANGES = {
    "hip_flexion": (D(-30), D(120)), "hip_adduction": (D(-45), D(30)), "hip_rotation": (D(-45), D(45)),
    "knee_angle": (D(-10), D(120)), "ankle_angle": (D(-50), D(20)), "subtalar_angle": (D(-15), D(35)),
    "mtp_angle": (D(-45), D(70)),
}

# Torque actuators (CoordinateActuator): pelvis residuals in N or N m per unit control, trunk and
# arms in N m per unit control (hypoload's default torque bound, docs/TRACKING.md).
RESIDUAL_OPTIMAL_FORCE, RESIDUAL_CONTROL = 1.0, 1000.0
TORQUE_OPTIMAL_FORCE = 150.0

# gait2392 muscle (right side) -> this model's names (Rajagopal et al. 2016 naming, which
# FORMULATION.md section 7 and src/muscle_strength.c use). gait2392's pectineus, quadratus
# femoris, gemelli and peroneus tertius have no counterpart there and are left out, as are its
# trunk muscles (the lumbar joint is torque-driven). gait2392's three adductor magnus bundles
# become four: add_mag1 -> addmagProx, add_mag3 (ischial tuberosity to the adductor tubercle)
# -> addmagIsch, and the middle bundle add_mag2 is split in two halves of its force: addmagMid
# (its own path) and addmagDist (its origin; insertion halfway between add_mag2's and add_mag3's
# femoral insertions, i.e. on the distal linea aspera).
MUSCLE_MAP = [
    ("glut_med1", "glmed1"), ("glut_med2", "glmed2"), ("glut_med3", "glmed3"),
    ("glut_min1", "glmin1"), ("glut_min2", "glmin2"), ("glut_min3", "glmin3"),
    ("semimem", "semimem"), ("semiten", "semiten"), ("bifemlh", "bflh"), ("bifemsh", "bfsh"),
    ("sar", "sart"), ("add_long", "addlong"), ("add_brev", "addbrev"),
    ("add_mag1", "addmagProx"), ("add_mag2", "addmagMid"), ("add_mag2+add_mag3", "addmagDist"),
    ("add_mag3", "addmagIsch"), ("tfl", "tfl"), ("grac", "grac"),
    ("glut_max1", "glmax1"), ("glut_max2", "glmax2"), ("glut_max3", "glmax3"),
    ("iliacus", "iliacus"), ("psoas", "psoas"), ("peri", "piri"), ("rect_fem", "recfem"),
    ("vas_med", "vasmed"), ("vas_int", "vasint"), ("vas_lat", "vaslat"),
    ("med_gas", "gasmed"), ("lat_gas", "gaslat"), ("soleus", "soleus"), ("tib_post", "tibpost"),
    ("flex_dig", "fdl"), ("flex_hal", "fhl"), ("tib_ant", "tibant"), ("per_brev", "perbrev"),
    ("per_long", "perlong"), ("ext_dig", "edl"), ("ext_hal", "ehl"),
]
LEG_BODIES = ("femur", "tibia", "talus", "calcn", "toes")
LEG_JOINTS = ("hip", "knee", "ankle", "subtalar", "mtp")


class SourceError(Exception):
    pass


# ---------------------------------------------------------------------------------------------
# SimmSpline (Forsythe, Malcolm & Moler 1977, as OpenSim evaluates it; linear outside the knots)
# ---------------------------------------------------------------------------------------------
def fmm_coefficients(x, y):
    n = len(x)
    if n == 2:
        s = (y[1] - y[0]) / (x[1] - x[0])
        return [s, s], [0.0, 0.0], [0.0, 0.0]
    b, c, d = [0.0] * n, [0.0] * n, [0.0] * n
    nm1 = n - 1
    d[0] = x[1] - x[0]
    c[1] = (y[1] - y[0]) / d[0]
    for i in range(1, nm1):
        d[i] = x[i + 1] - x[i]
        b[i] = 2.0 * (d[i - 1] + d[i])
        c[i + 1] = (y[i + 1] - y[i]) / d[i]
        c[i] = c[i + 1] - c[i]
    b[0], b[nm1] = -d[0], -d[n - 2]
    c[0] = c[nm1] = 0.0
    if n > 3:
        c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0])
        c[nm1] = c[n - 2] / (x[nm1] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4])
        c[0] = c[0] * d[0] ** 2 / (x[3] - x[0])
        c[nm1] = -c[nm1] * d[n - 2] ** 2 / (x[nm1] - x[n - 4])
    for i in range(1, n):
        t = d[i - 1] / b[i - 1]
        b[i] -= t * d[i - 1]
        c[i] -= t * c[i - 1]
    c[nm1] /= b[nm1]
    for i in range(n - 2, -1, -1):
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
    b[nm1] = (y[nm1] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[nm1])
    for i in range(nm1):
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
        d[i] = (c[i + 1] - c[i]) / d[i]
        c[i] *= 3.0
    c[nm1] *= 3.0
    d[nm1] = d[n - 2]
    return b, c, d


def spline_eval(x, y, u):
    b, c, d = fmm_coefficients(x, y)
    if u <= x[0]:
        return y[0] + b[0] * (u - x[0])
    if u >= x[-1]:
        return y[-1] + b[-1] * (u - x[-1])
    i = max(k for k in range(len(x) - 1) if x[k] <= u)
    t = u - x[i]
    return y[i] + t * (b[i] + t * (c[i] + t * d[i]))


def fn_eval(fn, u):
    kind = fn[0]
    if kind == "constant":
        return fn[1]
    if kind == "linear":
        return fn[1] * u + fn[2]
    return spline_eval(fn[1], fn[2], u)


# ---------------------------------------------------------------------------------------------
# reading the source (OpenSim 4.0 layout)
# ---------------------------------------------------------------------------------------------
def floats(el, tag, n, what):
    t = el.findtext(tag)
    if t is None:
        raise SourceError("%s: no <%s>" % (what, tag))
    v = [float(s) for s in t.split()]
    if n and len(v) != n:
        raise SourceError("%s: <%s> has %d numbers, expected %d" % (what, tag, len(v), n))
    return v


def read_function(el, what):
    """The function child of a TransformAxis or a *_location element."""
    for f in el:
        if f.tag == "LinearFunction":
            a, b = floats(f, "coefficients", 2, what)
            return ("linear", a, b)
        if f.tag == "Constant":
            return ("constant", float(f.findtext("value")))
        if f.tag in ("SimmSpline", "NaturalCubicSpline"):
            if f.tag != "SimmSpline":
                raise SourceError("%s: %s not supported (SimmSpline expected)" % (what, f.tag))
            return ("spline", floats(f, "x", 0, what), floats(f, "y", 0, what))
        if f.tag == "MultiplierFunction":   # a scaled subject's: scale x the inner function
            return scale_fn(read_function(f.find("function"), what), float(f.findtext("scale")))
    raise SourceError("%s: no Constant, LinearFunction, SimmSpline or MultiplierFunction" % what)


def body_of(path):
    return path.rsplit("/", 1)[-1]


class Source:
    """What the generator takes from a gait2392-family model: joints, bodies' masses, muscles."""

    def __init__(self, path):
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as e:
            raise SourceError("%s: %s" % (path, e))
        if root.tag != "OpenSimDocument" or int(root.get("Version", "0")) < 40000:
            raise SourceError("%s: an OpenSim 4.0 document (Version >= 40000) is expected; re-save "
                              "older models with OpenSim 4" % path)
        m = root.find("Model")
        self.path = path
        self.credits = (m.findtext("credits") or "").strip()
        self.publications = (m.findtext("publications") or "").strip()
        self.mass = {b.get("name"): float(b.findtext("mass")) for b in m.find("BodySet/objects")}
        self.joints = {}
        for j in m.find("JointSet/objects"):
            name = j.get("name")
            if j.tag != "CustomJoint":
                raise SourceError("%s: joint '%s' is a %s (gait2392's CustomJoints expected)" % (path, name, j.tag))
            frames = {f.get("name"): f for f in j.find("frames")}
            pf, cf = frames[j.findtext("socket_parent_frame")], frames[j.findtext("socket_child_frame")]
            for f in (pf, cf):
                if any(abs(a) > 1e-12 for a in floats(f, "orientation", 3, name)):
                    raise SourceError("%s: joint '%s': rotated offset frames not supported" % (path, name))
            coords = {}
            cs = j.find("coordinates")
            for c in (cs if cs is not None else []):
                coords[c.get("name")] = (float(c.findtext("default_value")), floats(c, "range", 2, name))
            axes = []
            for ax in j.find("SpatialTransform"):
                axes.append((ax.get("name"), (ax.findtext("coordinates") or "").strip(),
                             tuple(floats(ax, "axis", 3, name)), read_function(ax, name + "/" + ax.get("name"))))
            self.joints[name] = {"parent": body_of(pf.findtext("socket_parent")),
                                 "child": body_of(cf.findtext("socket_parent")),
                                 "in_parent": tuple(floats(pf, "translation", 3, name)),
                                 "in_child": tuple(floats(cf, "translation", 3, name)),
                                 "coords": coords, "axes": axes}
        for j in ["ground_pelvis", "back"] + ["%s_%s" % (jn, s) for s in "rl" for jn in LEG_JOINTS]:
            if j not in self.joints:
                raise SourceError("%s: no joint '%s' (a gait2392-family model is expected)" % (path, j))
        self.muscles = {}
        for f in m.find("ForceSet/objects"):
            gp = f.find("GeometryPath")
            if gp is None:
                continue
            wraps = gp.find("PathWrapSet/objects")
            if wraps is not None and len(wraps):
                raise SourceError("%s: muscle '%s' has path wrapping (not carried over)" % (path, f.get("name")))
            pts = []
            for p in gp.find("PathPointSet/objects"):
                body = body_of(p.findtext("socket_parent_frame"))
                what = "%s point %s" % (f.get("name"), p.get("name"))
                if p.tag == "PathPoint":
                    pts.append(("PathPoint", body, tuple(floats(p, "location", 3, what))))
                elif p.tag == "ConditionalPathPoint":
                    pts.append(("ConditionalPathPoint", body, tuple(floats(p, "location", 3, what)),
                                body_of(p.findtext("socket_coordinate")), tuple(floats(p, "range", 2, what))))
                elif p.tag == "MovingPathPoint":
                    fns = []
                    for a in "xyz":
                        fns.append((body_of(p.findtext("socket_%s_coordinate" % a)),
                                    read_function(p.find("%s_location" % a), what)))
                    pts.append(("MovingPathPoint", body, fns))
                else:
                    raise SourceError("%s: %s not supported" % (what, p.tag))
            self.muscles[f.get("name")] = {
                "fmax": float(f.findtext("max_isometric_force")),
                "lopt": float(f.findtext("optimal_fiber_length")),
                "lts": float(f.findtext("tendon_slack_length")),
                "pen": float(f.findtext("pennation_angle_at_optimal")),
                "path": pts}

    def total_mass(self):
        return sum(self.mass.values())


# ---------------------------------------------------------------------------------------------
# geometry helpers (every frame parallel to ground in the all-zero pose, as in gait2392)
# ---------------------------------------------------------------------------------------------
def joint_offset_zero(j):
    """Translation of the child's joint frame in the parent's joint frame at all coordinates 0."""
    t = [0.0, 0.0, 0.0]
    for name, coord, axis, fn in j["axes"]:
        if name.startswith("translation"):
            v = fn_eval(fn, 0.0)
            t = [t[i] + v * axis[i] for i in range(3)]
    return tuple(t)


def origins_zero(joints):
    """Body origins (pelvis frame) in the all-zero pose; joints: name -> dict as Source.joints."""
    o = {"pelvis": (0.0, 0.0, 0.0)}
    pending = [j for n, j in sorted(joints.items()) if n != "ground_pelvis"]
    while pending:
        rest = []
        for j in pending:
            if j["parent"] in o:
                o[j["child"]] = vadd(o[j["parent"]], j["in_parent"], joint_offset_zero(j), vscale(-1, j["in_child"]))
            else:
                rest.append(j)
        if len(rest) == len(pending):
            raise SourceError("joints do not form a tree from the pelvis")
        pending = rest
    return o


def point_zero(p):
    if p[0] == "MovingPathPoint":
        return tuple(fn_eval(fn, 0.0) for c, fn in p[2])
    return p[2]


def mtu_length_zero(path, origins):
    pts = []
    for p in path:
        if p[0] == "ConditionalPathPoint" and not (p[4][0] <= 0.0 <= p[4][1]):
            continue
        pts.append(vadd(origins[p[1]], point_zero(p)))
    return sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))


def is_knee(coord):
    return coord.startswith("knee_angle")


def flip_fn(fn, s):
    """f_new(q) = s f(-q): the knee re-parameterised with flexion positive, values scaled."""
    if fn[0] == "spline":
        return ("spline", [-x for x in reversed(fn[1])], [s * y for y in reversed(fn[2])])
    if fn[0] == "linear":
        return ("linear", -s * fn[1], s * fn[2])
    return ("constant", s * fn[1])


def scale_fn(fn, s):
    if fn[0] == "spline":
        return ("spline", fn[1], [s * y for y in fn[2]])
    if fn[0] == "linear":
        return ("linear", s * fn[1], s * fn[2])
    return ("constant", s * fn[1])


def scale_point(p, f):
    """A path element with positions scaled by f and knee functions re-parameterised."""
    if p[0] == "PathPoint":
        return (p[0], p[1], vscale(f, p[2]))
    if p[0] == "ConditionalPathPoint":
        lo, hi = p[4]
        if is_knee(p[3]):
            lo, hi = -hi, -lo
        return (p[0], p[1], vscale(f, p[2]), p[3], (lo, hi))
    return (p[0], p[1], [(c, flip_fn(fn, f) if is_knee(c) else scale_fn(fn, f)) for c, fn in p[2]])


def mirror_name(name):
    return name[:-2] + "_l" if name.endswith("_r") else name


# ---------------------------------------------------------------------------------------------
# derivation
# ---------------------------------------------------------------------------------------------
class Derived:
    pass


def inertia(m, L, r_sag, r_long, r_trans):
    """de Leva radii (fractions of L): sagittal -> Ixx, longitudinal -> Iyy, transverse -> Izz."""
    return (m * (r_sag * L) ** 2, m * (r_long * L) ** 2, m * (r_trans * L) ** 2)


def deleva_inertia(name, m, L):
    ln, mp, cm, rs, rt, rl = DELEVA[name]
    return inertia(m, L, rs / 100, rl / 100, rt / 100)


def derive(src):
    d = Derived()
    k = HEIGHT / DELEVA_STATURE
    seg = {n: v[0] * 1e-3 * k for n, v in DELEVA.items()}
    mass = {n: v[1] * 1e-2 * MASS for n, v in DELEVA.items()}
    d.k, d.seg = k, seg
    J = src.joints
    # ---- segment scale factors (right leg measured; the model is left-right symmetric) ----
    knee0 = joint_offset_zero(J["knee_r"])
    src_thigh = math.hypot(knee0[0], knee0[1])
    src_shank = math.hypot(*J["ankle_r"]["in_parent"][:2])
    s = {"femur": seg["thigh"] / src_thigh, "tibia": seg["shank"] / src_shank,
         "foot": HEIGHT / src.stature}
    s["pelvis"] = s["torso"] = 0.5 * (s["femur"] + s["tibia"])
    s["talus"] = s["calcn"] = s["toes"] = s["foot"]
    d.s, d.src_len = s, {"thigh": src_thigh, "shank": src_shank}

    def fac(body):
        return s[body[:-2] if body.endswith(("_r", "_l")) else body]

    # ---- joints of pelvis, trunk and legs: the source's, scaled, the knee flipped ----
    d.joints = {}
    for name in ["ground_pelvis", "back"] + ["%s_%s" % (jn, sd) for sd in "rl" for jn in LEG_JOINTS]:
        j = J[name]
        fp = 1.0 if j["parent"] == "ground" else fac(j["parent"])
        axes = []
        for an, coord, axis, fn in j["axes"]:
            if an.startswith("translation") and name != "ground_pelvis":
                fn = flip_fn(fn, fp) if is_knee(coord) else scale_fn(fn, fp)
            elif is_knee(coord):
                axis = vscale(-1, axis)
            axes.append((an, coord, axis, fn))
        coords = {}
        for c, (dv, rng) in j["coords"].items():
            coords[c] = (dv, LEG_RANGES.get(c[:-2], tuple(rng)))
        d.joints[name] = {"parent": j["parent"], "child": j["child"],
                          "in_parent": vscale(fp, j["in_parent"]),
                          "in_child": vscale(fac(j["child"]), j["in_child"]),
                          "coords": coords, "axes": axes,
                          "order": list(j["coords"].keys())}
    o = origins_zero(d.joints)
    d.origins = o
    # ---- standing pose: all angles 0, the calcaneal spheres just touching y = 0 ----
    calcn_sphere_y = min(y for b, x, y, z in SPHERES if b == "calcn")
    d.pelvis_ty = -(o["calcn_r"][1] + calcn_sphere_y - SPHERE_RADIUS)
    dv, rng = d.joints["ground_pelvis"]["coords"]["pelvis_ty"]
    d.joints["ground_pelvis"]["coords"]["pelvis_ty"] = (d.pelvis_ty, rng)

    # ---- inertial parameters ----
    bodies = {}
    hip = d.joints["hip_r"]["in_parent"]
    back = d.joints["back"]["in_parent"]
    L = seg["lower_trunk"]
    lt = DELEVA["lower_trunk"]
    midh = (hip[0], hip[1], 0.0)   # midpoint of the hip centres (pelvis frame)
    bodies["pelvis"] = (mass["lower_trunk"], (midh[0], midh[1] + (1 - lt[2] / 100) * L, 0.0),
                        deleva_inertia("lower_trunk", mass["lower_trunk"], L))
    # torso = middle trunk + upper trunk + head stacked on the vertical through MIDH (standing
    # erect; heights of de Leva's endpoints OMPH, XYPH, SUPR, VERT above MIDH)
    xyph = L + seg["mid_trunk"]
    supr = xyph + seg["upper_trunk"]
    vert = supr + seg["head"]
    parts = []
    for name, top in (("mid_trunk", xyph), ("upper_trunk", supr), ("head", vert)):
        cm = DELEVA[name][2] / 100
        parts.append((mass[name], (0.0, top - cm * seg[name], 0.0), deleva_inertia(name, mass[name], seg[name])))
    mt, c, I = composite(parts)
    bodies["torso"] = (mt, (midh[0] - back[0], midh[1] + c[1] - back[1], 0.0), I)
    th, sh = DELEVA["thigh"], DELEVA["shank"]
    knee0n = joint_offset_zero(d.joints["knee_r"])
    ankle = d.joints["ankle_r"]["in_parent"]
    bodies["femur"] = (mass["thigh"], vscale(th[2] / 100, knee0n), deleva_inertia("thigh", mass["thigh"], seg["thigh"]))
    bodies["tibia"] = (mass["shank"], vscale(sh[2] / 100, ankle), deleva_inertia("shank", mass["shank"], seg["shank"]))
    # foot: de Leva's foot mass shared between talus, calcaneus and toes as in the source; mass
    # centres and inertias are the source's, scaled (inertia by mass ratio x length factor^2)
    foot_src = sum(src.mass[b + "_r"] for b in ("talus", "calcn", "toes"))
    d.foot_inertial_src = {}
    for b in ("talus", "calcn", "toes"):
        el = src_body_inertial(src.path, b + "_r")
        share = src.mass[b + "_r"] / foot_src
        mb = mass["foot"] * share
        r = mb / src.mass[b + "_r"] * s["foot"] ** 2
        bodies[b] = (mb, vscale(s["foot"], el[0]), strict_triangle(tuple(r * v for v in el[1])))
    # arms (de Leva upper arm, forearm, hand; the forearm's mass and inertia shared equally by
    # ulna and radius): frames at the proximal joint centre, long axis -y, hanging vertically
    for name, key in (("humerus", "upper_arm"), ("hand", "hand")):
        cm = DELEVA[key][2] / 100
        bodies[name] = (mass[key], (0.0, -cm * seg[key], 0.0), deleva_inertia(key, mass[key], seg[key]))
    cm = DELEVA["forearm"][2] / 100
    fi = deleva_inertia("forearm", mass["forearm"] / 2, seg["forearm"])
    for name in ("ulna", "radius"):
        bodies[name] = (mass["forearm"] / 2, (0.0, -cm * seg["forearm"], 0.0), fi)
    d.bodies = bodies
    # shoulder: glenohumeral centre below the acromion (Rab et al. 2002), acromion at 0.818 H and
    # 0.259 H / 2 lateral (Drillis & Contini), over the hip centres (the plumb line of erect
    # standing passes through the shoulder joint and the greater trochanter, Kendall FP et al.
    # 2005 Muscles: Testing and Function, 5th ed.)
    biacromial = SHOULDER_WIDTH_PER_H * HEIGHT
    sjc_height = ACROMION_HEIGHT_PER_H * HEIGHT - SJC_BELOW_ACROMION_PER_BIACROMIAL * biacromial
    torso_y = d.pelvis_ty + back[1]
    d.shoulder = (midh[0] - back[0], sjc_height - torso_y, 0.5 * biacromial)
    d.elbow = (0.0, -seg["upper_arm"], 0.0)
    d.wrist = (0.0, -seg["forearm"], 0.0)
    d.sjc_height = sjc_height

    # ---- muscles ----
    d.f_scale = (MASS / src.force_mass) ** (2.0 / 3.0)
    src_o = origins_zero(src.joints)
    d.muscles = []
    for sd in "rl":
        for src_name, name in MUSCLE_MAP:
            d.muscles.append(derive_muscle(src, d, src_o, sd, src_name, name, fac))
    return d


def src_body_inertial(path, body):
    """(mass centre, principal inertias) of a source body."""
    m = ET.parse(path).getroot().find("Model")
    for b in m.find("BodySet/objects"):
        if b.get("name") == body:
            I = floats(b, "inertia", 6, body)
            if any(abs(v) > 1e-12 for v in I[3:]):
                raise SourceError("%s: body '%s' has products of inertia" % (path, body))
            return tuple(floats(b, "mass_center", 3, body)), tuple(I[:3])
    raise SourceError("%s: no body '%s'" % (path, body))


def strict_triangle(I):
    """Principal inertias with each at most 0.99 x the sum of the other two: gait2392's toes
    (1e-4, 2e-4, 1e-4 kg m^2) lie on the triangle-inequality boundary, which rounding can cross."""
    I = list(I)
    for k in range(3):
        others = sum(I) - I[k]
        I[k] = min(I[k], 0.99 * others)
    return tuple(I)


def composite(parts):
    """Mass, mass centre and inertia about it of parts [(m, centre, (Ixx, Iyy, Izz))]."""
    mt = sum(p[0] for p in parts)
    c = vscale(1 / mt, vadd(*[vscale(p[0], p[1]) for p in parts]))
    I = [0.0, 0.0, 0.0]
    for m, r, Io in parts:
        dx, dy, dz = r[0] - c[0], r[1] - c[1], r[2] - c[2]
        I[0] += Io[0] + m * (dy * dy + dz * dz)
        I[1] += Io[1] + m * (dx * dx + dz * dz)
        I[2] += Io[2] + m * (dx * dx + dy * dy)
    return mt, c, tuple(I)


def side_name(n, sd):
    return n + "_" + sd


def derive_muscle(src, d, src_o, sd, src_name, name, fac):
    def src_muscle(n):
        key = side_name(n, sd)
        if key not in src.muscles:
            raise SourceError("%s: no muscle '%s'" % (src.path, key))
        return src.muscles[key]
    if "+" in src_name:   # addmagDist: add_mag2's origin, insertion halfway to add_mag3's
        a, b = [src_muscle(n) for n in src_name.split("+")]
        ins = vscale(0.5, vadd(a["path"][-1][2], b["path"][-1][2]))
        path = [a["path"][0], ("PathPoint", a["path"][-1][1], ins)]
        base, fmax = a, 0.5 * a["fmax"]
    else:
        base = src_muscle(src_name)
        path = base["path"]
        fmax = base["fmax"] * (0.5 if src_name == "add_mag2" else 1.0)
    new_path = [scale_point(p, fac(p[1])) for p in path]
    # (addmagDist: add_mag2's fibre and tendon shares of its musculotendon length, applied to
    # the new bundle's length)
    l_src = mtu_length_zero(base["path"], src_o)
    l_new = mtu_length_zero(new_path, d.origins)
    # fibre and tendon keep their shares of the musculotendon length (OpenSim's ScaleTool rule)
    r = l_new / l_src
    return {"name": side_name(name, sd), "src": side_name(src_name, sd), "fmax": fmax * d.f_scale,
            "lopt": base["lopt"] * r, "lts": base["lts"] * r, "pen": base["pen"], "path": new_path,
            "ratio": r, "l0": l_new}


# ---------------------------------------------------------------------------------------------
# writing (OpenSim 4.0 document layout)
# ---------------------------------------------------------------------------------------------
def write_custom_joint(w, name, parent, child, in_parent, in_child, coords, axes):
    """coords: [(name, default, range)]; axes: six (name, coordinate or '', axis, function)."""
    w.open("CustomJoint", name=name)
    w.leaf("socket_parent_frame", parent + "_offset")
    w.leaf("socket_child_frame", child + "_offset")
    if coords:
        w.open("coordinates")
        for c in coords:
            write_coord(w, *c)
        w.close("coordinates")
    w.open("frames")
    write_frame(w, parent + "_offset", "/ground" if parent == "ground" else "/bodyset/" + parent, in_parent)
    write_frame(w, child + "_offset", "/bodyset/" + child, in_child)
    w.close("frames")
    w.open("SpatialTransform")
    for an, coord, axis, fn in axes:
        w.open("TransformAxis", name=an)
        w.leaf("coordinates", coord)
        w.leaf("axis", vec(axis))
        write_function(w, fn)
        w.close("TransformAxis")
    w.close("SpatialTransform")
    w.close("CustomJoint")


def rotations(spec, sd):
    """Six TransformAxes from up to three (coordinate, right-side axis); the left side mirrors
    the x and y axes (as gait2392's left hip)."""
    axes, used = [], []
    for i, (coord, axis) in enumerate(spec):
        if sd == "l":
            axis = (-axis[0], -axis[1], axis[2])
        axes.append(("rotation%d" % (i + 1), coord, axis, ("linear", 1.0, 0.0)))
        used.append(tuple(abs(a) for a in axis))
    for u in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
        if len(axes) < 3 and u not in used:
            axes.append(("rotation%d" % (len(axes) + 1), "", u, ("constant", 0.0)))
    for i, u in enumerate(((1, 0, 0), (0, 1, 0), (0, 0, 1))):
        axes.append(("translation%d" % (i + 1), "", u, ("constant", 0.0)))
    return axes


def arm_joints(d, sd):
    """(joint, parent, child, in_parent, coords, axes) of one arm."""
    z = 1 if sd == "r" else -1
    sh = (d.shoulder[0], d.shoulder[1], z * d.shoulder[2])
    c = lambda n: n + "_" + sd
    return [
        ("acromial_" + sd, "torso", c("humerus"), sh,
         [(c(n), 0.0, rng) for n, a, rng in ARM_COORDS], rotations([(c(n), a) for n, a, rng in ARM_COORDS], sd)),
        ("elbow_" + sd, c("humerus"), c("ulna"), d.elbow,
         [(c("elbow_flex"), 0.0, ELBOW_RANGE)], rotations([(c("elbow_flex"), (0, 0, 1))], sd)),
        ("radioulnar_" + sd, c("ulna"), c("radius"), (0.0, 0.0, 0.0),
         [(c("pro_sup"), 0.0, PRO_SUP_RANGE)], rotations([(c("pro_sup"), (0, 1, 0))], sd)),
        ("radius_hand_" + sd, c("radius"), c("hand"), d.wrist,
         [(c(n), 0.0, rng) for n, a, rng in WRIST_COORDS], rotations([(c(n), a) for n, a, rng in WRIST_COORDS], sd)),
    ]


# Marker set: a standard lower-body + trunk set (the Plug-in Gait / Helen Hayes landmarks: ASIS,
# PSIS, lateral thigh, femoral epicondyles, lateral shank, malleoli, heel, second and fifth
# metatarsal heads, hallux, C7, T10, clavicle, sternum, acromion) plus elbow, wrist and hand
# markers so that every coordinate of the model is seen by inverse kinematics. Placed on the
# model's own joint centres:
# * ASIS: Bell AL, Pedersen DR, Brand RA (1990) A comparison of the accuracy of several hip
#   center location prediction methods. J Biomech 23:617-621: the hip centre lies 19 % posterior,
#   30 % distal and 36 % lateral of the inter-ASIS distance W from the ASIS midpoint, so
#   W = |hip z| / 0.36 and each ASIS is at hip + (0.19 W, 0.30 W) forward and up, W/2 lateral.
# * acromion: the glenohumeral centre lies 17 % of the biacromial distance below it (Rab et al.
#   2002, as the shoulder placement above).
# * the rest are this project's placement, not measured anatomy: skin markers at the published
#   segment's surface distances below, chosen as round numbers for a 1.82 m man (PSIS 0.16 m
#   behind the ASIS and 0.045 m from the midline; epicondyles and malleoli +-0.05 m and +-0.035 m
#   about the knee and ankle centres, elbow +-0.035 m, wrist +-0.03 m; thigh and shank markers
#   0.08 m and 0.05 m lateral at mid-segment; heel 0.02 m behind the calcaneal sphere 1 at the
#   mtp height; trunk markers about the shoulder centres' midpoint).
BELL_POSTERIOR, BELL_DISTAL, BELL_LATERAL = 0.19, 0.30, 0.36


def marker_set(d):
    """[(name, body, location)] of the right side and the trunk; the left mirrors z."""
    hip = d.joints["hip_r"]["in_parent"]
    w_asis = abs(hip[2]) / BELL_LATERAL
    asis = (hip[0] + BELL_POSTERIOR * w_asis, hip[1] + BELL_DISTAL * w_asis, 0.5 * w_asis)
    knee = joint_offset_zero(d.joints["knee_r"])
    ankle = d.joints["ankle_r"]["in_parent"]
    mtp = d.joints["mtp_r"]["in_parent"]
    sh = d.shoulder
    biacromial = SHOULDER_WIDTH_PER_H * HEIGHT
    acromion = (sh[0], sh[1] + SJC_BELOW_ACROMION_PER_BIACROMIAL * biacromial, sh[2])
    el, wr = d.elbow, d.wrist
    hand = d.seg["hand"]
    heel = SPHERES[0]
    side = [
        ("ASI", "pelvis", asis),
        ("PSI", "pelvis", (asis[0] - 0.16, asis[1], 0.045)),
        ("THI", "femur", (0.5 * knee[0], 0.5 * knee[1], 0.08)),
        ("KNE", "femur", (knee[0], knee[1], 0.05)),
        ("KNM", "femur", (knee[0], knee[1], -0.05)),
        ("TIB", "tibia", (0.5 * ankle[0], 0.5 * ankle[1], 0.05)),
        ("ANK", "tibia", (ankle[0], ankle[1], 0.035)),
        ("MED", "tibia", (ankle[0], ankle[1], -0.035)),
        ("HEE", "calcn", (heel[1] - 0.02, mtp[1] + 0.01, heel[3])),
        ("TOE", "calcn", (mtp[0], mtp[1] + 0.02, mtp[2])),
        ("5MT", "calcn", (mtp[0] - 0.02, mtp[1], mtp[2] + 0.04)),
        ("HLX", "toes", (0.05, 0.005, -0.015)),
        ("SHO", "torso", acromion),
        ("UPA", "humerus", (0.0, 0.5 * el[1], 0.04)),
        ("ELB", "humerus", (el[0], el[1], 0.035)),
        ("ELM", "humerus", (el[0], el[1], -0.035)),
        ("WRB", "ulna", (wr[0], wr[1], -0.03)),
        ("FRA", "radius", (0.0, 0.5 * wr[1], 0.035)),
        ("WRA", "radius", (wr[0], wr[1], 0.03)),
        ("FIN", "hand", (0.0, -hand, 0.0)),
        ("MC5", "hand", (0.0, -0.8 * hand, -0.03)),
    ]
    trunk = [
        ("C7", "torso", (sh[0] - 0.07, sh[1] + 0.07, 0.0)),
        ("T10", "torso", (sh[0] - 0.12, sh[1] - 0.20, 0.0)),
        ("CLAV", "torso", (sh[0] + 0.06, sh[1] + 0.03, 0.0)),
        ("STRN", "torso", (sh[0] + 0.11, sh[1] - 0.17, 0.0)),
    ]
    return side, trunk


def body_inertial(d, name):
    key = name[:-2] if name.endswith(("_r", "_l")) else name
    m, c, I = d.bodies[key]
    if name.endswith("_l"):
        c = (c[0], c[1], -c[2])
    return m, c, I


BODY_ORDER = (["pelvis"] + ["%s_r" % b for b in LEG_BODIES] + ["%s_l" % b for b in LEG_BODIES] + ["torso"] +
              ["%s_%s" % (b, sd) for sd in "rl" for b in ("humerus", "ulna", "radius", "hand")])


def write_model(src, d):
    w = W()
    w.lines.append('<?xml version="1.0" encoding="UTF-8" ?>')
    w.open("OpenSimDocument", Version="40000")
    w.open("Model", name="fullbody3d")
    w.leaf("credits", xml_text(
        "hypoload project; generated by tools/gen_fullbody3d.py (sources: docs/MODELS.md). Legs, "
        "pelvis, lumbar joint and muscle geometry adapted (scaled, renamed, muscles converted to "
        "DeGrooteFregly2016Muscle, inertias and arms replaced) from OpenSim gait2392, whose credits "
        "follow: " + src.credits))
    w.leaf("publications", xml_text(
        "de Leva P 1996 J Biomech 29:1223-1230; Rab G et al. 2002 Gait Posture 15:113-119; "
        "Falisse A et al. 2019 J R Soc Interface 16:20190402; gait2392: " + src.publications))
    w.leaf("length_units", "meters")
    w.leaf("force_units", "N")
    w.leaf("gravity", "0 -9.81 0")
    w.open("Ground", name="ground")
    w.close("Ground")

    w.open("BodySet", name="bodyset")
    w.open("objects")
    for b in BODY_ORDER:
        m, c, I = body_inertial(d, b)
        w.open("Body", name=b)
        w.leaf("mass", num(m))
        w.leaf("mass_center", vec(c))
        w.leaf("inertia", vec(tuple(I) + (0, 0, 0)))
        w.close("Body")
    w.close("objects")
    w.close("BodySet")

    w.open("JointSet", name="jointset")
    w.open("objects")
    order = ["ground_pelvis"] + ["%s_r" % j for j in LEG_JOINTS] + ["%s_l" % j for j in LEG_JOINTS] + ["back"]
    for name in order:
        j = d.joints[name]
        coords = [(c,) + j["coords"][c] for c in j["order"]]
        write_custom_joint(w, name, j["parent"], j["child"], j["in_parent"], j["in_child"], coords, j["axes"])
    for sd in "rl":
        for name, parent, child, p, coords, axes in arm_joints(d, sd):
            write_custom_joint(w, name, parent, child, p, (0, 0, 0), coords, axes)
    w.close("objects")
    w.close("JointSet")
    w.open("ConstraintSet", name="constraintset")
    w.leaf("objects", "")
    w.close("ConstraintSet")

    coord_joint = {}
    for name in order:
        for c in d.joints[name]["order"]:
            coord_joint[c] = name
    w.open("ForceSet", name="forceset")
    w.open("objects")
    for mu in d.muscles:
        write_muscle(w, mu, coord_joint)
    # torque actuators: pelvis residuals, lumbar and arms
    act = [c for c in d.joints["ground_pelvis"]["order"]] + [c for c in d.joints["back"]["order"]]
    for sd in "rl":
        for name, parent, child, p, coords, axes in arm_joints(d, sd):
            act += [c[0] for c in coords]
            for c in coords:
                coord_joint[c[0]] = name
    for c in act:
        pelvis = c.startswith("pelvis")
        w.open("CoordinateActuator", name="tau_" + c)
        w.leaf("appliesForce", "true")
        lim = RESIDUAL_CONTROL if pelvis else 1.0
        w.leaf("min_control", num(-lim))
        w.leaf("max_control", num(lim))
        w.leaf("coordinate", c)
        w.leaf("optimal_force", num(RESIDUAL_OPTIMAL_FORCE if pelvis else TORQUE_OPTIMAL_FORCE))
        w.close("CoordinateActuator")
    w.close("objects")
    w.close("ForceSet")

    w.open("MarkerSet", name="markerset")
    w.open("objects")
    for sd in "rl":
        for i, (b, x, y, z) in enumerate(SPHERES):
            w.open("Marker", name="contact_sphere%d_%s" % (i + 1, sd))
            w.leaf("socket_parent_frame", "/bodyset/%s_%s" % (b, sd))
            w.leaf("location", " ".join(repr(v) for v in (x, y, z if sd == "r" else -z)))
            w.leaf("fixed", "true")
            w.close("Marker")
    side, trunk = marker_set(d)
    for sd in "rl":
        for name, body, (x, y, z) in side:
            w.open("Marker", name=sd.upper() + name)
            w.leaf("socket_parent_frame", "/bodyset/%s" % (body if body in ("pelvis", "torso") else body + "_" + sd))
            w.leaf("location", " ".join(repr(float(v)) for v in (x, y, z if sd == "r" else -z)))
            w.leaf("fixed", "false")
            w.close("Marker")
    for name, body, loc in trunk:
        w.open("Marker", name=name)
        w.leaf("socket_parent_frame", "/bodyset/" + body)
        w.leaf("location", " ".join(repr(float(v)) for v in loc))
        w.leaf("fixed", "false")
        w.close("Marker")
    w.close("objects")
    w.close("MarkerSet")
    w.close("Model")
    w.close("OpenSimDocument")
    return "\n".join(w.lines) + "\n"


def xml_text(t):
    return t.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def summary(src, d):
    out = ["fullbody3d derivation from %s (H = %.2f m, m = %.1f kg, de Leva scale k = %.5f)" % (src.path, HEIGHT, MASS, d.k)]
    out.append("  source thigh %.4f m, shank %.4f m; de Leva thigh %.4f, shank %.4f" % (
        d.src_len["thigh"], d.src_len["shank"], d.seg["thigh"], d.seg["shank"]))
    out.append("  scale factors: " + ", ".join("%s %.4f" % kv for kv in sorted(d.s.items())))
    out.append("  pelvis_ty standing %.4f m; shoulder centre height %.4f m, in torso %s" % (d.pelvis_ty, d.sjc_height, vec(d.shoulder)))
    tot = sum(body_inertial(d, b)[0] for b in BODY_ORDER)
    out.append("  total mass %.6f kg (source %.4f kg)" % (tot, src.total_mass()))
    for b in sorted(d.bodies):
        m, c, I = d.bodies[b]
        out.append("  body %-8s m %.4f com %s I %s" % (b, m, vec(c), vec(I)))
    out.append("  F_max scale (%.2f / %.2f kg)^(2/3) = %.4f" % (MASS, src.force_mass, d.f_scale))
    for mu in d.muscles:
        if mu["name"].endswith("_r"):
            out.append("  %-13s <- %-18s F %.1f N  l_opt %.4f  l_ts %.4f  pen %.3f  (length ratio %.4f, l0 %.4f)" % (
                mu["name"], mu["src"], mu["fmax"], mu["lopt"], mu["lts"], mu["pen"], mu["ratio"], mu["l0"]))
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("source", help="gait2392 model (OpenSim 4.0 layout), e.g. opensim-models "
                    "Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim")
    ap.add_argument("-o", "--output", default="stdlib/models/fullbody3d.osim")
    ap.add_argument("-v", "--verbose", action="store_true", help="print the derived values")
    ap.add_argument("--source-stature", type=float, default=SRC_STATURE,
                    help="stature of the source's subject, m (scales the foot; default 1.80)")
    ap.add_argument("--source-mass", type=float, default=None,
                    help="body mass the source's muscle forces belong to, kg (default: the "
                    "source model's total mass; a scaled subject keeps the generic forces)")
    a = ap.parse_args()
    try:
        src = Source(a.source)
        src.stature = a.source_stature
        src.force_mass = a.source_mass or src.total_mass()
        d = derive(src)
        text = write_model(src, d)
    except (SourceError, KeyError, ValueError, TypeError, AttributeError) as e:
        print("gen_fullbody3d.py: %s: %s" % (a.source, e), file=sys.stderr)
        return 1
    with open(a.output, "w") as f:
        f.write(text)
    if a.verbose:
        print(summary(src, d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
