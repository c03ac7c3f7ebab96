"""cowburn2024.py: the published results of Cowburn et al. 2024 (Front. Physiol. 15:1329765), for
comparison with a finished study (tools/paper_compare.py). Mean and SD over the participant's five
hops per gravity level, as printed in the paper (Results, Tables 1 and 2).

  LEVELS              the gravity levels (fraction of 1 g)
  TABLE1[level]       vertical GRF per hopping cycle: (peak BW, sd, impulse BW s, sd)
  TABLE2[level]       {joint: (njm_peak, sd, njm_impulse, sd, jrf_peak, sd, jrf_impulse, sd)}, NJM
                      peak in N m/kg and impulse as printed ("N m kg^-1 s"; see NJM_IMPULSE_NOTE),
                      vertical JRF peak in BW and impulse in BW s
  CONTACT[level]      contact time (s, sd); FREQUENCY[level] hop frequency (Hz, sd)
  REPS[level]         repetitions for a 3.37 % quadriceps CSA gain (mean, sd); SETS[level] sets per
                      session (12 repetitions a set, 3 sessions a week)"""

LEVELS = (0.17, 0.25, 0.37, 0.50, 1.00)

TABLE1 = {
    0.17: (0.67, 0.06, 0.09, 0.01),
    0.25: (0.97, 0.04, 0.13, 0.01),
    0.37: (1.37, 0.08, 0.20, 0.01),
    0.50: (1.48, 0.05, 0.24, 0.01),
    1.00: (2.76, 0.15, 0.57, 0.00),
}

TABLE2 = {
    0.17: {"hip": (-0.46, 0.09, 2.10, 0.29, 4.49, 0.59, 1.18, 0.08),
           "knee": (0.55, 0.07, 2.49, 0.32, 2.49, 0.18, 0.76, 0.04),
           "ankle": (0.22, 0.02, 1.05, 0.16, 1.61, 0.08, 0.36, 0.01)},
    0.25: {"hip": (-0.61, 0.12, 2.34, 0.36, 4.74, 0.58, 1.03, 0.09),
           "knee": (0.55, 0.08, 2.05, 0.28, 2.85, 0.22, 0.68, 0.05),
           "ankle": (0.34, 0.02, 1.64, 0.17, 2.08, 0.14, 0.39, 0.03)},
    0.37: {"hip": (-0.61, 0.09, 2.75, 0.38, 5.43, 0.37, 1.27, 0.08),
           "knee": (0.44, 0.12, 1.70, 0.51, 4.63, 0.23, 1.01, 0.05),
           "ankle": (1.16, 0.13, 5.57, 0.61, 4.85, 0.38, 0.80, 0.06)},
    0.50: {"hip": (-0.62, 0.17, 3.03, 0.80, 5.27, 0.68, 1.28, 0.12),
           "knee": (0.56, 0.24, 2.34, 1.06, 5.07, 0.37, 1.13, 0.05),
           "ankle": (1.46, 0.17, 7.02, 0.82, 5.15, 0.45, 0.89, 0.08)},
    1.00: {"hip": (0.70, 0.35, 3.79, 1.89, 6.64, 0.58, 1.83, 0.09),
           "knee": (3.16, 0.15, 16.09, 0.97, 15.40, 2.87, 2.99, 0.50),
           "ankle": (3.56, 0.18, 25.23, 0.61, 13.10, 0.83, 3.02, 0.16)},
}

# The printed NJM impulses cannot be per-kg time integrals of the printed peaks (impulse / peak
# is 4.5 to 7 s over a cycle of about 0.5 s) and the hip's are positive where its peaks are
# negative: they are probably unnormalised (N m s) and/or of |NJM|. Compare them with caution.
NJM_IMPULSE_NOTE = ("the paper's NJM impulses are not per-kg integrals of its peaks (impulse/peak 4.5-7 s "
                    "over a 0.5 s cycle; hip impulses positive where hip peaks are negative): compare "
                    "with caution")

CONTACT = {0.17: (0.29, 0.02), 0.25: (0.27, 0.02), 0.37: (0.28, 0.01), 0.50: (0.32, 0.02), 1.00: (0.34, 0.01)}
FREQUENCY = {0.17: (1.88, 0.08), 0.25: (2.33, 0.14), 0.37: (2.03, 0.04), 0.50: (2.16, 0.08), 1.00: (1.85, 0.01)}

REPS = {0.17: (1426, 99), 0.25: (1334, 138), 0.37: (1164, 130), 0.50: (1025, 184), 1.00: (252, 14)}
SETS = {0.17: 40, 0.25: 38, 0.37: 33, 0.50: 29, 1.00: 7}


def level_of(gravity, tol=0.006):
    """The paper's level nearest to `gravity` (fraction of 1 g), or None if none is within tol."""
    best = min(LEVELS, key=lambda lv: abs(lv - gravity))
    return best if abs(best - gravity) <= tol else None
