#!/usr/bin/env python3
"""gen_hopper2d.py: writes stdlib/models/hopper2d.osim, hypoload's bundled planar hopping model.

Every number below is either a published value (cited next to it; docs/MODELS.md lists the
sources segment by segment and muscle by muscle) or computed here from them. Run from the
project root:   python3 tools/gen_hopper2d.py [-o stdlib/models/hopper2d.osim]
Output is deterministic (same bytes on every run). Python 3 standard library only.
"""
import argparse
import math
import sys

# ---------------------------------------------------------------------------------------------
# Subject (issue 10; FORMULATION.md: 79.9 kg, 1.82 m)
# ---------------------------------------------------------------------------------------------
HEIGHT = 1.82   # m
MASS = 79.9     # kg

# ---------------------------------------------------------------------------------------------
# de Leva P (1996) Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters.
# J Biomech 29:1223-1230, Table 4, males (reference stature 1741 mm, mass 73.0 kg).
# length mm, mass % of body mass, CM % of length from the first (proximal) endpoint,
# radii of gyration % of length about the sagittal (antero-posterior), transverse
# (medio-lateral) and longitudinal axes.
# ---------------------------------------------------------------------------------------------
DELEVA_STATURE = 1.741
DELEVA = {
    # name:        (length, mass%, cm%, r_sag%, r_trans%, r_long%)   endpoints
    "head":        (242.9, 6.94, 50.02, 30.3, 31.5, 26.1),  # VERT - CERV
    "upper_trunk": (170.7, 15.96, 29.99, 71.6, 45.4, 65.9),  # SUPR - XYPH
    "mid_trunk":   (215.5, 16.33, 45.02, 48.2, 38.3, 46.8),  # XYPH - OMPH
    "lower_trunk": (145.7, 11.17, 61.15, 61.5, 55.1, 58.7),  # OMPH - MIDH (hip centres)
    "upper_arm":   (281.7, 2.71, 57.72, 28.5, 26.9, 15.8),   # SJC - EJC
    "forearm":     (268.9, 1.62, 45.74, 27.6, 26.5, 12.1),   # EJC - WJC
    "hand":        (86.2, 0.61, 79.00, 62.8, 51.3, 40.1),    # WJC - MET3
    "thigh":       (422.2, 14.16, 40.95, 32.9, 32.9, 14.9),  # HJC - KJC
    "shank":       (434.0, 4.33, 44.59, 25.5, 24.9, 10.3),   # KJC - LMAL
    "foot":        (258.1, 1.37, 44.15, 25.7, 24.5, 12.4),   # HEEL - TTIP
}
# Drillis R, Contini R (1966), as tabulated in Winter DA (2009) Biomechanics and Motor Control
# of Human Movement, 4th ed., Fig. 4.1: shoulder (biacromial) width 0.259 H.
SHOULDER_WIDTH_PER_H = 0.259

# ---------------------------------------------------------------------------------------------
# Musculoskeletal geometry: OpenSim gait2392 (Delp SL et al. 1990, IEEE TBME 37:757-767;
# Anderson FC, Pandy MG 1999/2001; Yamaguchi GT, Zajac FE 1989 knee kinematics), as scaled to
# OpenSim's example subject in opensim-models "subject01_simbody_adjusted_StaticOp" (read in
# ../shared/oracle/03_joint_reaction_gait2392, blob given in its MANIFEST.md). Positions are in
# that model's body frames, m; knee_angle there is negative in flexion (this model flips it).
# ---------------------------------------------------------------------------------------------
SRC = {
    "hip_in_pelvis": (-0.0724376, -0.0677245, 0.0855522),
    "back_in_pelvis": (-0.103175, 0.083503, 0.0),
    "ankle_in_tibia": (0.0, -0.425065, 0.0),
    "calcn_in_talus": (-0.0543287, -0.0467314, 0.00882271),   # subtalar joint centre
    "mtp_in_calcn": (0.183643, -0.00205417, 0.00110925),
    "heel_in_calcn": (-0.0205417, 0.0205417, 0.0),            # marker R.Heel
    "toe_tip_in_calcn": (0.26704204, 0.00513542, 0.0),        # marker R.Toe.Tip
    # knee translations (femur frame) as SimmSplines of the source knee angle (rad)
    "knee_tx": ([-2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066, -0.174533, 0.197344,
                 0.337395, 0.490178, 1.52146, 2.0944],
                [-0.003671168, 0.0020535596, 0.0047151564, 0.004703684, 0.0024321488,
                 -0.00114724, -0.003556444, -0.00599662348, -0.0062352494, -0.00639471576,
                 -0.0062352494, -0.00602301]),
    "knee_ty": ([-2.0944, -1.22173, -0.523599, -0.349066, -0.174533, 0.159149, 2.0944],
                [-0.484823624, -0.468303368, -0.45774876, -0.456142624, -0.454995384,
                 -0.45346267136, -0.45430704]),
}
# gait2392 generic model's subject: 1.80 m, 75.16 kg (OpenSim gait2392 documentation); the
# muscle forces of gait2392 belong to it and are scaled here by (mass ratio)^(2/3).
SRC_GENERIC_MASS = 75.16

# Muscles: (F_max N, l_opt m, l_ts m, pennation rad, path) of the gait2392 subject above.
# Path elements: ('PathPoint', body, xyz) | ('ConditionalPathPoint', body, xyz, coord, range) |
# ('MovingPathPoint', body, [(knots, values) for x, y, z]) with functions of the source knee angle.
SRC_MUSCLES = {
    'semimem_r': (1288.0, 0.09098535, 0.40829678, 0.26179939,
        [('PathPoint', 'pelvis', [-0.12212958, -0.09986552, 0.0732675]), ('ConditionalPathPoint', 'tibia_r', [-0.0344006, -0.03478612, -0.01869297], 'knee_angle_r', [-0.55850536, 0.17453293]), ('PathPoint', 'tibia_r', [-0.02669012, -0.04716243, -0.0193454])]),
    'semiten_r': (410.0, 0.22527412, 0.2863559, 0.08726646,
        [('PathPoint', 'pelvis', [-0.12945531, -0.11258052, 0.06187421]), ('ConditionalPathPoint', 'tibia_r', [-0.04154762, -0.02826187, -0.02250867], 'knee_angle_r', [-0.33161256, 0.17453293]), ('PathPoint', 'tibia_r', [-0.03283873, -0.05221378, -0.02261741]), ('PathPoint', 'tibia_r', [-0.01117031, -0.07374382, -0.02421881]), ('PathPoint', 'tibia_r', [0.00266901, -0.0945028, -0.01907849])]),
    'bifemlh_r': (896.0, 0.12363108, 0.36975901, 0.0,
        [('PathPoint', 'pelvis', [-0.12905572, -0.10509087, 0.07114663]), ('PathPoint', 'tibia_r', [-0.02975454, -0.03558683, 0.02909223]), ('PathPoint', 'tibia_r', [-0.02313144, -0.05565384, 0.03390634])]),
    'bifemsh_r': (804.0, 0.19144489, 0.09848899, 0.40142573,
        [('PathPoint', 'femur_r', [0.0057362, -0.24218236, 0.02684542]), ('PathPoint', 'tibia_r', [-0.02975454, -0.03558683, 0.02909223]), ('PathPoint', 'tibia_r', [-0.02313144, -0.05565384, 0.03390634])]),
    'glut_max1_r': (573.0, 0.151587, 0.13343926, 0.08726646,
        [('PathPoint', 'pelvis', [-0.12243696, 0.06270411, 0.07172039]), ('PathPoint', 'pelvis', [-0.1322729, 0.00122949, 0.09077753]), ('PathPoint', 'femur_r', [-0.05242887, -0.02845155, 0.04497181]), ('PathPoint', 'femur_r', [-0.03177855, -0.06493378, 0.05392028])]),
    'glut_max2_r': (819.0, 0.15939471, 0.13770835, 0.0,
        [('PathPoint', 'pelvis', [-0.13821544, 0.01803256, 0.05768369]), ('PathPoint', 'pelvis', [-0.1409818, -0.05327801, 0.09364634]), ('PathPoint', 'femur_r', [-0.04887242, -0.06080372, 0.03361413]), ('PathPoint', 'femur_r', [-0.01789694, -0.11655958, 0.04806936])]),
    'glut_max3_r': (552.0, 0.15628839, 0.15737373, 0.08726646,
        [('PathPoint', 'pelvis', [-0.15942419, -0.03217172, 0.00594255]), ('PathPoint', 'pelvis', [-0.15665783, -0.1077855, 0.04129045]), ('PathPoint', 'femur_r', [-0.03430248, -0.11942768, 0.01548774]), ('PathPoint', 'femur_r', [-0.00688344, -0.16279336, 0.04715156])]),
    'iliacus_r': (1073.0, 0.10616412, 0.10616412, 0.12217305,
        [('PathPoint', 'pelvis', [-0.06905649, 0.03739706, 0.08749888]), ('PathPoint', 'pelvis', [-0.02643409, -0.05635174, 0.0830932]), ('ConditionalPathPoint', 'pelvis', [-0.02950782, -0.08247845, 0.08360549], 'hip_flexion_r', [-1.57079633, 0.78539816]), ('PathPoint', 'femur_r', [0.00195031, -0.06229513, 0.00653927]), ('PathPoint', 'femur_r', [-0.02214173, -0.0712436, 0.0147994])]),
    'psoas_r': (1113.0, 0.10517229, 0.16827566, 0.13962634,
        [('PathPoint', 'pelvis', [-0.06629013, 0.09087998, 0.02961028]), ('PathPoint', 'pelvis', [-0.02438493, -0.05840089, 0.0777654]), ('ConditionalPathPoint', 'pelvis', [-0.02950782, -0.08247845, 0.08360549], 'hip_flexion_r', [-1.57079633, 0.78539816]), ('PathPoint', 'femur_r', [0.00183558, -0.05816507, 0.00435951]), ('PathPoint', 'femur_r', [-0.02156811, -0.06849023, 0.0119313])]),
    'rect_fem_r': (1169.0, 0.13046235, 0.35476604, 0.08726646,
        [('PathPoint', 'pelvis', [-0.03022502, -0.03186435, 0.09917906]), ('ConditionalPathPoint', 'femur_r', [0.03831782, -0.46233772, 0.00217976], 'knee_angle_r', [-2.61799388, -1.45996792]), ('MovingPathPoint', 'tibia_r', [([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.015401683, 0.017787285, 0.02719239, 0.029316033, 0.03040845, 0.036149792, 0.041722986, 0.0445727, 0.047835616, 0.052816685, 0.061048808, 0.061058001, 0.061067195, 0.062581711, 0.06622511, 0.072462196, 0.056689916]), ([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.023142905, 0.023488592, 0.024825865, 0.024989367, 0.025024064, 0.024632412, 0.023959129, 0.023571034, 0.023150912, 0.022503133, 0.020743167, 0.020740596, 0.020738026, 0.020286963, 0.018955324, 0.01577228, -0.06660411]), ([-2.0944, 0.1745], [0.001383932, 0.001383932])])]),
    'vas_med_r': (1294.0, 0.1031382, 0.14601587, 0.08726646,
        [('PathPoint', 'femur_r', [0.01606136, -0.24080568, 0.02156811]), ('PathPoint', 'femur_r', [0.04084174, -0.31767076, 0.00103252]), ('ConditionalPathPoint', 'femur_r', [0.04244788, -0.46440275, -0.0143405], 'knee_angle_r', [-2.61799388, -1.21003677]), ('ConditionalPathPoint', 'femur_r', [0.03143438, -0.48815062, -0.01502884], 'knee_angle_r', [-2.61799388, -1.7800613]), ('MovingPathPoint', 'tibia_r', [([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.009698369, 0.012084002, 0.021487623, 0.023610971, 0.024703387, 0.030442455, 0.036000723, 0.038836202, 0.042076877, 0.047030366, 0.055316363, 0.055325754, 0.055335145, 0.056881492, 0.060632838, 0.067170434, 0.062210916]), ([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.022158138, 0.022503825, 0.0238496, 0.024014486, 0.02404948, 0.023671369, 0.023091205, 0.022802952, 0.022572132, 0.022376404, 0.021541597, 0.021540213, 0.021538829, 0.021289326, 0.020446807, 0.018116562, -0.064867374]), ([-2.0944, 2.0944], [-0.014432436, -0.014432436])])]),
    'vas_int_r': (1365.0, 0.10137427, 0.15847012, 0.05235988,
        [('PathPoint', 'femur_r', [0.03326996, -0.22072898, 0.03556444]), ('PathPoint', 'femur_r', [0.03843254, -0.23908482, 0.03269634]), ('ConditionalPathPoint', 'femur_r', [0.03935033, -0.46233772, 0.00630982], 'knee_angle_r', [-2.61799388, -1.41999988]), ('MovingPathPoint', 'tibia_r', [([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.008178347, 0.01056395, 0.019972316, 0.022096455, 0.023189069, 0.028935551, 0.034545419, 0.037436355, 0.040783395, 0.04599469, 0.054826649, 0.054836831, 0.054846914, 0.05651554, 0.060568781, 0.067651351, 0.064137152]), ([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.0253052, 0.025650887, 0.026998936, 0.027164217, 0.027199309, 0.026824857, 0.026268714, 0.026005371, 0.025818936, 0.02571435, 0.02500202, 0.025000834, 0.024999549, 0.024765071, 0.023941137, 0.021578271, -0.067783615]), ([-2.0944, 2.0944], [0.001779341, 0.001779341])])]),
    'vas_lat_r': (1871.0, 0.09705652, 0.18140325, 0.08726646,
        [('PathPoint', 'femur_r', [0.00550675, -0.2126983, 0.04003868]), ('PathPoint', 'femur_r', [0.03086076, -0.29724988, 0.04692212]), ('ConditionalPathPoint', 'femur_r', [0.04141536, -0.46233772, 0.02351842], 'knee_angle_r', [-2.61799388, -1.21003677]), ('ConditionalPathPoint', 'femur_r', [0.02902517, -0.48677393, 0.02110922], 'knee_angle_r', [-2.61799388, -1.92003671]), ('MovingPathPoint', 'tibia_r', [([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.014125697, 0.0165113, 0.025913636, 0.028036786, 0.029129203, 0.034866096, 0.040409337, 0.043227221, 0.046431321, 0.05127884, 0.059267588, 0.059276485, 0.059285481, 0.06075235, 0.064288692, 0.07036969, 0.057706612]), ([-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066, -0.174533, 0.0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944], [0.02128468, 0.021630366, 0.022969518, 0.023133316, 0.023168112, 0.022779425, 0.022127297, 0.021762433, 0.021387585, 0.020854969, 0.019361607, 0.019359432, 0.019357257, 0.018969756, 0.017801322, 0.014933914, -0.064592169]), ([-2.0944, 2.0944], [0.016310629, 0.016310629])])]),
    'med_gas_r': (1558.0, 0.0600858, 0.39055771, 0.29670597,
        [('PathPoint', 'femur_r', [-0.02179756, -0.4507506, -0.02696014]), ('ConditionalPathPoint', 'femur_r', [-0.0344172, -0.46141993, -0.02959879], 'knee_angle_r', [-0.78539816, 0.17453293]), ('PathPoint', 'calcn_r', [0.0, 0.03183963, -0.00544355])]),
    'lat_gas_r': (683.0, 0.06400235, 0.38001395, 0.13962634,
        [('PathPoint', 'femur_r', [-0.02523928, -0.4527009, 0.03120493]), ('ConditionalPathPoint', 'femur_r', [-0.0344172, -0.46096103, 0.03143438], 'knee_angle_r', [-0.78539816, 0.17453293]), ('PathPoint', 'calcn_r', [0.0, 0.03183963, -0.00544355])]),
    'soleus_r': (3549.0, 0.0502888, 0.25144401, 0.43633231,
        [('PathPoint', 'tibia_r', [-0.00237246, -0.15154058, 0.00701851]), ('PathPoint', 'calcn_r', [0.0, 0.03183963, -0.00544355])]),
    'tib_ant_r': (905.0, 0.09791263, 0.22280118, 0.08726646,
        [('PathPoint', 'tibia_r', [0.01769456, -0.16053614, 0.01136801]), ('PathPoint', 'tibia_r', [0.03252241, -0.39056544, -0.01749686]), ('PathPoint', 'calcn_r', [0.11975808, 0.01828211, -0.03132609])]),
}

# This model's muscles: name (Rajagopal 2016 naming, which hypoload's Handsfield strength scaling
# and FORMULATION.md use) -> the gait2392 elements they come from. glmax_r lumps gait2392's three
# gluteus maximus bundles: forces summed, path and fibre/tendon lengths of the middle bundle.
MUSCLES = [
    ("iliacus_r", ["iliacus_r"]),
    ("psoas_r", ["psoas_r"]),
    ("glmax_r", ["glut_max2_r", "glut_max1_r", "glut_max3_r"]),
    ("semimem_r", ["semimem_r"]),
    ("semiten_r", ["semiten_r"]),
    ("bflh_r", ["bifemlh_r"]),
    ("bfsh_r", ["bifemsh_r"]),
    ("recfem_r", ["rect_fem_r"]),
    ("vaslat_r", ["vas_lat_r"]),
    ("vasint_r", ["vas_int_r"]),
    ("vasmed_r", ["vas_med_r"]),
    ("gasmed_r", ["med_gas_r"]),
    ("gaslat_r", ["lat_gas_r"]),
    ("soleus_r", ["soleus_r"]),
    ("tibant_r", ["tib_ant_r"]),
]

# Contact spheres: FORMULATION.md section 3 (Falisse et al. 2019 code's initial layout; the same
# numbers as hypoload's contact_foot_layout()), radius 0.02 m (Cowburn et al. 2024).
SPHERES = [  # (body, x, y, z) in the body frame, m
    ("calcn", 0.00190115788407966, -0.021859, -0.00382630379623308),
    ("calcn", 0.148386399942063, -0.021859, -0.028713422052654),
    ("calcn", 0.133001170607051, -0.021859, 0.0516362473449566),
    ("toes", 0.06, -0.0214476, -0.0187603084619177),
    ("calcn", 0.0662346661991635, -0.021859, 0.0263641606741698),
    ("toes", 0.045, -0.0214476, 0.0618569567549652),
]
SPHERE_RADIUS = 0.02

# Trunk: "weld" (default, rigid) or "pin" (lumbar_extension about z at gait2392's back joint)
LUMBAR = "weld"

# Left leg posture (welded, tucked behind as in single-leg hopping): rad
LEFT_HIP_FLEXION = math.radians(20.0)
LEFT_KNEE_FLEXION = math.radians(90.0)

# Coordinate ranges (gait2392 / Rajagopal 2016 ranges, flexion and dorsiflexion positive)
RANGES = {
    "pelvis_tilt": (-math.pi / 2, math.pi / 2), "pelvis_tx": (-5.0, 5.0), "pelvis_ty": (-1.0, 2.0),
    "hip_flexion_r": (math.radians(-30), math.radians(120)),
    "knee_angle_r": (math.radians(-10), math.radians(120)),
    "ankle_angle_r": (math.radians(-40), math.radians(30)),
}


# ---------------------------------------------------------------------------------------------
# derivation
# ---------------------------------------------------------------------------------------------
def lerp(knots, values, x):
    """Piecewise-linear value (used only for the welded left knee and l_opt/l_ts scaling)."""
    if x <= knots[0]:
        return values[0]
    for i in range(1, len(knots)):
        if x <= knots[i]:
            t = (x - knots[i - 1]) / (knots[i] - knots[i - 1])
            return values[i - 1] + t * (values[i] - values[i - 1])
    return values[-1]


def vadd(*vs):
    return tuple(sum(c) for c in zip(*vs))


def vscale(s, v):
    return tuple(s * c for c in v)


def rotz(a, v):
    c, s = math.cos(a), math.sin(a)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


class Derived:
    pass


def derive():
    d = Derived()
    k = HEIGHT / DELEVA_STATURE
    seg = {n: v[0] * 1e-3 * k for n, v in DELEVA.items()}   # scaled lengths, m
    mass = {n: v[1] * 1e-2 * MASS for n, v in DELEVA.items()}
    d.seg, d.segmass, d.k = seg, mass, k
    # source segment lengths, measured in the source model itself
    knee0 = (lerp(*SRC["knee_tx"], 0.0), lerp(*SRC["knee_ty"], 0.0), 0.0)
    src_thigh = math.hypot(knee0[0], knee0[1])
    src_shank = -SRC["ankle_in_tibia"][1]
    h, t = SRC["heel_in_calcn"], SRC["toe_tip_in_calcn"]
    src_foot = math.dist(h, t)
    d.s = {"femur": seg["thigh"] / src_thigh, "tibia": seg["shank"] / src_shank,
           "foot": seg["foot"] / src_foot}
    d.s["pelvis"] = 0.5 * (d.s["femur"] + d.s["tibia"])
    d.s["torso"] = d.s["pelvis"]
    d.src_len = {"thigh": src_thigh, "shank": src_shank, "foot": src_foot}
    sp, sf, st, sc = d.s["pelvis"], d.s["femur"], d.s["tibia"], d.s["foot"]
    d.hip = vscale(sp, SRC["hip_in_pelvis"])
    d.back = vscale(sp, SRC["back_in_pelvis"])
    d.ankle = vscale(st, SRC["ankle_in_tibia"])
    d.ankle_in_calcn = vscale(-sc, SRC["calcn_in_talus"])
    d.mtp = vscale(sc, SRC["mtp_in_calcn"])
    d.heel = vscale(sc, h)
    d.toe_tip = vscale(sc, t)
    # knee splines in this model's angle q = -theta (flexion positive), values scaled
    def flip(spl, s):
        xs, ys = spl
        return ([-x for x in reversed(xs)], [s * y for y in reversed(ys)])
    d.knee_tx = flip(SRC["knee_tx"], sf)
    d.knee_ty = flip(SRC["knee_ty"], sf)
    d.knee0 = (lerp(*d.knee_tx, 0.0), lerp(*d.knee_ty, 0.0), 0.0)

    # ---- standing pose: every angle 0, the heel sphere just touching y = 0 ----
    heel_sphere = (SPHERES[0][1], SPHERES[0][2], SPHERES[0][3])
    foot_to_sphere = vadd(vscale(-1, d.ankle_in_calcn), heel_sphere)
    low = vadd(d.hip, d.knee0, d.ankle, foot_to_sphere)
    d.pelvis_ty = -(low[1] - SPHERE_RADIUS)
    d.ankle_height = -(foot_to_sphere[1] - SPHERE_RADIUS)

    # ---- inertial parameters ----
    def inertia(m, L, rx, ry, rz):
        return (m * (rx * L) ** 2, m * (ry * L) ** 2, m * (rz * L) ** 2)

    bodies = {}
    # pelvis = de Leva lower trunk; CM on the vertical through the hip-centre midpoint MIDH
    L = seg["lower_trunk"]
    lt = DELEVA["lower_trunk"]
    midh = (d.hip[0], d.hip[1], 0.0)
    com = (midh[0], midh[1] + (1 - lt[2] / 100) * L, 0.0)
    bodies["pelvis"] = (mass["lower_trunk"], com,
                        inertia(mass["lower_trunk"], L, lt[3] / 100, lt[5] / 100, lt[4] / 100))
    # torso = mid + upper trunk, head, both arms hanging (welded: the trunk is rigid).
    # Heights above MIDH of de Leva's endpoints (standing, segments vertical): OMPH, XYPH,
    # SUPR (= CERV level for the trunk length, de Leva Table 4), VERT; shoulder centres at SUPR.
    omph = L
    xyph = omph + seg["mid_trunk"]
    supr = xyph + seg["upper_trunk"]
    vert = supr + seg["head"]
    zsh = 0.5 * SHOULDER_WIDTH_PER_H * HEIGHT
    parts = []  # (mass, (x, y, z) above MIDH, (Ixx, Iyy, Izz) own)
    def seg_part(name, top, down=True, z=0.0):
        Ls, (ln, mp, cm, rs, rt, rl) = seg[name], DELEVA[name]
        y = top - cm / 100 * Ls if down else top + cm / 100 * Ls
        return (mass[name], (0.0, y, z), inertia(mass[name], Ls, rs / 100, rl / 100, rt / 100))
    parts.append(seg_part("mid_trunk", xyph))
    parts.append(seg_part("upper_trunk", supr))
    parts.append(seg_part("head", vert))
    for zz in (zsh, -zsh):
        parts.append(seg_part("upper_arm", supr, z=zz))
        parts.append(seg_part("forearm", supr - seg["upper_arm"], z=zz))
        parts.append(seg_part("hand", supr - seg["upper_arm"] - seg["forearm"], z=zz))
    mt = sum(p[0] for p in parts)
    c = vscale(1 / mt, vadd(*[vscale(p[0], p[1]) for p in parts]))
    I = [0.0, 0.0, 0.0]
    for m, r, Io in parts:
        dx, dy, dz = r[0] - c[0], r[1] - c[1], r[2] - c[2]
        I[0] += Io[0] + m * (dy * dy + dz * dz)
        I[1] += Io[1] + m * (dx * dx + dz * dz)
        I[2] += Io[2] + m * (dx * dx + dy * dy)
    # torso frame origin = back joint (pelvis frame), axes parallel to the pelvis
    com_t = (midh[0] - d.back[0], midh[1] + c[1] - d.back[1], 0.0)
    bodies["torso"] = (mt, com_t, tuple(I))
    d.torso_parts = parts
    # thigh: CM on the HJC -> KJC line (femur frame, knee at 0)
    th = DELEVA["thigh"]
    bodies["femur"] = (mass["thigh"], vscale(th[2] / 100, d.knee0),
                       inertia(mass["thigh"], seg["thigh"], th[3] / 100, th[5] / 100, th[4] / 100))
    sh = DELEVA["shank"]
    bodies["tibia"] = (mass["shank"], vscale(sh[2] / 100, d.ankle),
                       inertia(mass["shank"], seg["shank"], sh[3] / 100, sh[5] / 100, sh[4] / 100))
    fo = DELEVA["foot"]
    # foot: CM on HEEL -> TTIP; long axis = calcn x: Ixx longitudinal, Iyy "sagittal" r,
    # Izz transverse (the sagittal-plane rotation axis)
    bodies["calcn"] = (mass["foot"], vadd(d.heel, vscale(fo[2] / 100, vadd(d.toe_tip, vscale(-1, d.heel)))),
                       inertia(mass["foot"], seg["foot"], fo[5] / 100, fo[3] / 100, fo[4] / 100))
    bodies["toes"] = (0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # foot mass is all on calcn
    d.bodies = bodies

    # left knee weld: source angle theta = -flexion
    d.knee_l = (sf * lerp(*SRC["knee_tx"], -LEFT_KNEE_FLEXION),
                sf * lerp(*SRC["knee_ty"], -LEFT_KNEE_FLEXION), 0.0)

    # ---- muscles ----
    d.f_scale = (MASS / SRC_GENERIC_MASS) ** (2.0 / 3.0)
    d.muscles = []
    for name, srcs in MUSCLES:
        fmax = sum(SRC_MUSCLES[s][0] for s in srcs) * d.f_scale
        f0, lopt, lts, pen, path = SRC_MUSCLES[srcs[0]]
        new_path = [scale_point(p, d.s) for p in path]
        l_src = mtu_length_zero(path, src_frames())
        l_new = mtu_length_zero(new_path, new_frames(d))
        r = l_new / l_src
        d.muscles.append({"name": name, "src": srcs, "fmax": fmax, "lopt": lopt * r,
                          "lts": lts * r, "pen": pen, "path": new_path, "ratio": r,
                          "l0": l_new})
    return d


def body_scale_key(body):
    b = body.rsplit("_", 1)[0] if body.endswith(("_r", "_l")) else body
    return {"pelvis": "pelvis", "torso": "torso", "femur": "femur", "tibia": "tibia",
            "calcn": "foot", "toes": "foot", "talus": "foot"}[b]


def flip_fn(f, s):
    xs, ys = f
    return ([-x for x in reversed(xs)], [s * y for y in reversed(ys)])


def scale_point(p, s):
    """A source path element in this model: positions scaled by its body's factor; the knee
    coordinate flipped (q = -theta)."""
    kind, body = p[0], p[1]
    f = s[body_scale_key(body)]
    if kind == "PathPoint":
        return (kind, body, vscale(f, p[2]))
    if kind == "ConditionalPathPoint":
        lo, hi = p[4]
        if p[3] == "knee_angle_r":
            lo, hi = -hi, -lo
        return (kind, body, vscale(f, p[2]), p[3], (lo, hi))
    return (kind, body, [flip_fn(fn, f) for fn in p[2]])


def src_frames():
    """Body origins of the source model at every angle 0 (all frames parallel), pelvis frame."""
    k0 = (lerp(*SRC["knee_tx"], 0.0), lerp(*SRC["knee_ty"], 0.0), 0.0)
    o = {"pelvis": (0, 0, 0)}
    o["femur_r"] = SRC["hip_in_pelvis"]
    o["tibia_r"] = vadd(o["femur_r"], k0)
    o["talus_r"] = vadd(o["tibia_r"], SRC["ankle_in_tibia"])
    o["calcn_r"] = vadd(o["talus_r"], SRC["calcn_in_talus"])
    return o


def new_frames(d):
    o = {"pelvis": (0, 0, 0)}
    o["femur_r"] = d.hip
    o["tibia_r"] = vadd(o["femur_r"], d.knee0)
    o["calcn_r"] = vadd(o["tibia_r"], d.ankle, vscale(-1, d.ankle_in_calcn))
    return o


def mtu_length_zero(path, origins):
    pts = []
    for p in path:
        kind, body = p[0], p[1]
        if kind == "PathPoint":
            loc = p[2]
        elif kind == "ConditionalPathPoint":
            if not (p[4][0] <= 0.0 <= p[4][1]):
                continue
            loc = p[2]
        else:
            loc = tuple(lerp(fx, fy, 0.0) for fx, fy in p[2])
        pts.append(vadd(origins[body], loc))
    return sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))


# ---------------------------------------------------------------------------------------------
# writing (OpenSim 4.0 document layout)
# ---------------------------------------------------------------------------------------------
def num(x):
    if x == 0:
        return "0"
    return repr(round(x, 10)) if abs(x) >= 1e-4 else "%.10g" % x


def vec(v):
    return " ".join(num(x) for x in v)


class W:
    def __init__(self):
        self.lines = []
        self.depth = 0

    def open(self, tag, **attrs):
        a = "".join(' %s="%s"' % kv for kv in attrs.items())
        self.lines.append("\t" * self.depth + "<%s%s>" % (tag, a))
        self.depth += 1

    def close(self, tag):
        self.depth -= 1
        self.lines.append("\t" * self.depth + "</%s>" % tag)

    def leaf(self, tag, text, **attrs):
        a = "".join(' %s="%s"' % kv for kv in attrs.items())
        self.lines.append("\t" * self.depth + "<%s%s>%s</%s>" % (tag, a, text, tag))

    def comment(self, text):
        self.lines.append("\t" * self.depth + "<!-- %s -->" % text)


def write_spline(w, name, knots, values):
    w.open("SimmSpline", name=name)
    w.leaf("x", vec(knots))
    w.leaf("y", vec(values))
    w.close("SimmSpline")


def write_frame(w, name, parent, p, r=(0, 0, 0)):
    w.open("PhysicalOffsetFrame", name=name)
    w.leaf("socket_parent", parent)
    w.leaf("translation", vec(p))
    w.leaf("orientation", vec(r))
    w.close("PhysicalOffsetFrame")


def write_coord(w, name, default, rng, locked=False):
    w.open("Coordinate", name=name)
    w.leaf("default_value", num(default))
    w.leaf("default_speed_value", "0")
    w.leaf("range", vec(rng))
    w.leaf("clamped", "false")
    w.leaf("locked", "true" if locked else "false")
    w.close("Coordinate")


def write_joint(w, kind, name, parent, child, pin_parent, pin_child, coords=(), r_parent=(0, 0, 0),
                spatial=None):
    w.open(kind, name=name)
    w.leaf("socket_parent_frame", parent + "_offset")
    w.leaf("socket_child_frame", child + "_offset")
    if coords:
        w.open("coordinates")
        for c in coords:
            write_coord(w, *c)
        w.close("coordinates")
    w.open("frames")
    write_frame(w, parent + "_offset", "/bodyset/" + parent if parent != "ground" else "/ground",
                pin_parent, r_parent)
    write_frame(w, child + "_offset", "/bodyset/" + child, pin_child)
    w.close("frames")
    if spatial:
        spatial(w)
    w.close(kind)


def transform_axis(w, name, axis, coord=None, fn=None):
    """fn: None (Constant 0), 'identity', or ('spline', knots, values)."""
    w.open("TransformAxis", name=name)
    w.leaf("coordinates", coord or "")
    w.leaf("axis", vec(axis))
    if fn is None:
        w.open("Constant", name="function")
        w.leaf("value", "0")
        w.close("Constant")
    elif fn == "identity":
        w.open("LinearFunction", name="function")
        w.leaf("coefficients", "1 0")
        w.close("LinearFunction")
    else:
        write_spline(w, "function", fn[1], fn[2])
    w.close("TransformAxis")


def write_function(w, fn, name="function"):
    """fn: ('constant', v) | ('linear', slope, intercept) | ('spline', knots, values); name None
    writes no name attribute (a MovingPathPoint's x/y/z_location)."""
    attrs = {"name": name} if name else {}
    if fn[0] == "constant":
        w.open("Constant", **attrs)
        w.leaf("value", num(fn[1]))
        w.close("Constant")
    elif fn[0] == "linear":
        w.open("LinearFunction", **attrs)
        w.leaf("coefficients", vec(fn[1:]))
        w.close("LinearFunction")
    else:
        w.open("SimmSpline", **attrs)
        w.leaf("x", vec(fn[1]))
        w.leaf("y", vec(fn[2]))
        w.close("SimmSpline")


def write_muscle(w, mu, coord_joint):
    """A DeGrooteFregly2016Muscle: mu has name, fmax, lopt, lts, pen and path, a list of
    ('PathPoint', body, xyz) | ('ConditionalPathPoint', body, xyz, coord, range) |
    ('MovingPathPoint', body, [(coord, fn) for x, y, z]); coord_joint names each coordinate's joint."""
    w.open("DeGrooteFregly2016Muscle", name=mu["name"])
    w.leaf("appliesForce", "true")
    w.leaf("min_control", "0")
    w.leaf("max_control", "1")
    w.open("GeometryPath", name="path")
    w.open("PathPointSet")
    w.open("objects")
    for i, p in enumerate(mu["path"]):
        kind, body = p[0], p[1]
        w.open(kind, name="%s-P%d" % (mu["name"], i + 1))
        w.leaf("socket_parent_frame", "/bodyset/" + body)
        if kind == "MovingPathPoint":
            for ax, (c, fn) in zip("xyz", p[2]):
                w.leaf("socket_%s_coordinate" % ax, "/jointset/%s/%s" % (coord_joint[c], c))
            for ax, (c, fn) in zip("xyz", p[2]):
                w.open("%s_location" % ax)
                write_function(w, fn, name=None)
                w.close("%s_location" % ax)
        else:
            w.leaf("location", vec(p[2]))
        if kind == "ConditionalPathPoint":
            w.leaf("socket_coordinate", "/jointset/%s/%s" % (coord_joint[p[3]], p[3]))
            w.leaf("range", vec(p[4]))
        w.close(kind)
    w.close("objects")
    w.close("PathPointSet")
    w.close("GeometryPath")
    write_muscle_properties(w, mu["fmax"], mu["lopt"], mu["lts"], mu["pen"])
    w.close("DeGrooteFregly2016Muscle")


def write_muscle_properties(w, fmax, lopt, lts, pen):
    """A DeGrooteFregly2016Muscle's properties after its path (FORMULATION.md sections 1-2)."""
    # no <optimal_force>: OpenSim's DeGrooteFregly2016Muscle rejects any value read from a
    # file ("The optimal_force property is ignored for this Force")
    w.leaf("max_isometric_force", num(fmax))
    w.leaf("optimal_fiber_length", num(lopt))
    w.leaf("tendon_slack_length", num(lts))
    w.leaf("pennation_angle_at_optimal", num(pen))
    w.leaf("max_contraction_velocity", "10")
    w.leaf("activation_time_constant", "0.015")
    w.leaf("deactivation_time_constant", "0.06")
    w.leaf("default_activation", "0.05")
    w.leaf("default_normalized_tendon_force", "0.5")
    w.leaf("active_force_width_scale", "1")
    w.leaf("fiber_damping", "0.01")
    w.leaf("ignore_passive_fiber_force", "false")
    w.leaf("passive_fiber_strain_at_one_norm_force", "0.6")
    w.leaf("tendon_strain_at_one_norm_force", "0.049")


def write_model(d):
    w = W()
    w.lines.append('<?xml version="1.0" encoding="UTF-8" ?>')
    w.open("OpenSimDocument", Version="40000")
    w.open("Model", name="hopper2d")
    w.leaf("credits", "hypoload project; generated by tools/gen_hopper2d.py (sources: docs/MODELS.md)")
    w.leaf("publications", "de Leva 1996 J Biomech 29:1223; Delp et al. 1990 IEEE TBME 37:757 "
           "(OpenSim gait2392); Falisse et al. 2019 J R Soc Interface 16:20190402")
    w.leaf("length_units", "meters")
    w.leaf("force_units", "N")
    w.leaf("gravity", "0 -9.81 0")
    w.open("Ground", name="ground")
    w.close("Ground")

    # ---- bodies ----
    w.open("BodySet", name="bodyset")
    w.open("objects")
    def body(name, key, mirror=False):
        m, c, I = d.bodies[key]
        if mirror:
            c = (c[0], c[1], -c[2])
        w.open("Body", name=name)
        w.leaf("mass", num(m))
        w.leaf("mass_center", vec(c))
        w.leaf("inertia", vec(tuple(I) + (0, 0, 0)))
        w.close("Body")
    body("pelvis", "pelvis")
    body("torso", "torso")
    for side in "rl":
        body("femur_" + side, "femur", side == "l")
        body("tibia_" + side, "tibia", side == "l")
        body("calcn_" + side, "calcn", side == "l")
        body("toes_" + side, "toes", side == "l")
    w.close("objects")
    w.close("BodySet")

    # ---- joints ----
    R = RANGES
    w.open("JointSet", name="jointset")
    w.open("objects")
    def pelvis_spatial(w):
        w.open("SpatialTransform")
        transform_axis(w, "rotation1", (0, 0, 1), "pelvis_tilt", "identity")
        transform_axis(w, "rotation2", (1, 0, 0))
        transform_axis(w, "rotation3", (0, 1, 0))
        transform_axis(w, "translation1", (1, 0, 0), "pelvis_tx", "identity")
        transform_axis(w, "translation2", (0, 1, 0), "pelvis_ty", "identity")
        transform_axis(w, "translation3", (0, 0, 1))
        w.close("SpatialTransform")
    write_joint(w, "CustomJoint", "ground_pelvis", "ground", "pelvis", (0, 0, 0), (0, 0, 0),
                [("pelvis_tilt", 0.0, R["pelvis_tilt"]), ("pelvis_tx", 0.0, R["pelvis_tx"]),
                 ("pelvis_ty", d.pelvis_ty, R["pelvis_ty"])], spatial=pelvis_spatial)
    if LUMBAR == "pin":  # optional lumbar extension (docs/MODELS.md: rigid by default)
        write_joint(w, "PinJoint", "back", "pelvis", "torso", d.back, (0, 0, 0),
                    [("lumbar_extension", 0.0, (-math.pi / 2, math.pi / 2))])
    else:
        write_joint(w, "WeldJoint", "back", "pelvis", "torso", d.back, (0, 0, 0))
    write_joint(w, "PinJoint", "hip_r", "pelvis", "femur_r", d.hip, (0, 0, 0),
                [("hip_flexion_r", 0.0, R["hip_flexion_r"])])
    def knee_spatial(w):
        w.open("SpatialTransform")
        # flexion positive: rotation about -z (the source's knee angle is negative in flexion)
        transform_axis(w, "rotation1", (0, 0, -1), "knee_angle_r", "identity")
        transform_axis(w, "rotation2", (0, 1, 0))
        transform_axis(w, "rotation3", (1, 0, 0))
        transform_axis(w, "translation1", (1, 0, 0), "knee_angle_r", ("spline",) + tuple(d.knee_tx))
        transform_axis(w, "translation2", (0, 1, 0), "knee_angle_r", ("spline",) + tuple(d.knee_ty))
        transform_axis(w, "translation3", (0, 0, 1))
        w.close("SpatialTransform")
    write_joint(w, "CustomJoint", "knee_r", "femur_r", "tibia_r", (0, 0, 0), (0, 0, 0),
                [("knee_angle_r", 0.0, R["knee_angle_r"])], spatial=knee_spatial)
    write_joint(w, "PinJoint", "ankle_r", "tibia_r", "calcn_r", d.ankle, d.ankle_in_calcn,
                [("ankle_angle_r", 0.0, R["ankle_angle_r"])])
    write_joint(w, "WeldJoint", "mtp_r", "calcn_r", "toes_r", d.mtp, (0, 0, 0))
    mz = lambda v: (v[0], v[1], -v[2])
    write_joint(w, "WeldJoint", "hip_l", "pelvis", "femur_l", mz(d.hip), (0, 0, 0),
                r_parent=(0, 0, LEFT_HIP_FLEXION))
    write_joint(w, "WeldJoint", "knee_l", "femur_l", "tibia_l", mz(d.knee_l), (0, 0, 0),
                r_parent=(0, 0, -LEFT_KNEE_FLEXION))
    write_joint(w, "WeldJoint", "ankle_l", "tibia_l", "calcn_l", mz(d.ankle), mz(d.ankle_in_calcn))
    write_joint(w, "WeldJoint", "mtp_l", "calcn_l", "toes_l", mz(d.mtp), (0, 0, 0))
    w.close("objects")
    w.close("JointSet")
    w.open("ConstraintSet", name="constraintset")
    w.leaf("objects", "")
    w.close("ConstraintSet")

    # ---- muscles ----
    w.open("ForceSet", name="forceset")
    w.open("objects")
    coord_joint = {"knee_angle_r": "knee_r", "hip_flexion_r": "hip_r"}
    for mu in d.muscles:
        path = [(p[0], p[1], [("knee_angle_r", ("spline",) + tuple(fn)) for fn in p[2]])
                if p[0] == "MovingPathPoint" else p for p in mu["path"]]
        write_muscle(w, dict(mu, path=path), coord_joint)
    w.close("objects")
    w.close("ForceSet")

    # ---- markers: contact sphere centres (hypoload reads markers; no contact elements) ----
    w.open("MarkerSet", name="markerset")
    w.open("objects")
    for side in "r":  # the tucked left foot never touches the ground
        for i, (b, x, y, z) in enumerate(SPHERES):
            w.open("Marker", name="contact_sphere%d_%s" % (i + 1, side))
            w.leaf("socket_parent_frame", "/bodyset/%s_%s" % (b, side))
            w.leaf("location", " ".join(repr(c) for c in (x, y, z if side == "r" else -z)))
            w.leaf("fixed", "true")
            w.close("Marker")
    w.close("objects")
    w.close("MarkerSet")
    w.close("Model")
    w.close("OpenSimDocument")
    return "\n".join(w.lines) + "\n"


def summary(d):
    out = ["hopper2d derivation (H = %.2f m, m = %.1f kg, de Leva scale k = %.5f)" % (HEIGHT, MASS, d.k)]
    for n in ("thigh", "shank", "foot"):
        out.append("  %-6s de Leva %.4f m  source %.4f m" % (n, d.seg[n], d.src_len[n]))
    out.append("  scale factors: " + ", ".join("%s %.4f" % kv for kv in sorted(d.s.items())))
    out.append("  pelvis_ty standing %.4f m, ankle centre height %.4f m" % (d.pelvis_ty, d.ankle_height))
    tot = d.bodies["pelvis"][0] + d.bodies["torso"][0] + 2 * sum(d.bodies[b][0] for b in ("femur", "tibia", "calcn", "toes"))
    out.append("  total mass %.6f kg" % tot)
    for b, (m, c, I) in d.bodies.items():
        out.append("  body %-7s m %.4f com %s I %s" % (b, m, vec(c), vec(I)))
    out.append("  F_max scale (mass ratio)^(2/3) = %.4f" % d.f_scale)
    for mu in d.muscles:
        out.append("  %-10s F %.1f N  l_opt %.4f  l_ts %.4f  pen %.3f  (length ratio %.4f, l0 %.4f)" % (
            mu["name"], mu["fmax"], mu["lopt"], mu["lts"], mu["pen"], mu["ratio"], mu["l0"]))
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", "--output", default="stdlib/models/hopper2d.osim")
    ap.add_argument("-v", "--verbose", action="store_true", help="print the derived values")
    ap.add_argument("--lumbar", choices=("weld", "pin"), default="weld",
                    help="trunk joint (default weld: rigid trunk)")
    a = ap.parse_args()
    global LUMBAR
    LUMBAR = a.lumbar
    d = derive()
    text = write_model(d)
    with open(a.output, "w") as f:
        f.write(text)
    if a.verbose:
        print(summary(d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
