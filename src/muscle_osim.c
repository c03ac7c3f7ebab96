/* muscle_osim.c: De Groote muscle parameters from any OpenSim muscle class read by osim.h. */
#include "hypoload/muscle.h"

#include <math.h>
#include <stdio.h>

int muscle_params_from_osim(const OsimModel *m, int k, MuscleParams *p, HlError *err) {
  if (k < 0 || k >= m->nmuscles) {
    return hl_error(err, HL_ERR_INPUT, "%s: muscle index %d out of range (model has %d)", m->file,
                    k, m->nmuscles);
  }
  const OsimMuscle *mu = &m->muscles[k];
  if (mu->cls == OSIM_MUSCLE_OTHER) {
    return hl_error(err, HL_ERR_UNSUPPORTED,
                    "%s:%d: '%s' is a %s, not a muscle (expected Thelen2003Muscle, "
                    "Millard2012EquilibriumMuscle, DeGrooteFregly2016Muscle, ...)",
                    m->file, mu->line, mu->name, mu->type);
  }
  /* Class defaults where the file gives nothing: pennation 0, 10 optimal lengths per second. */
  double alpha = isnan(mu->pennation_angle_at_optimal) ? 0.0 : mu->pennation_angle_at_optimal;
  double vmax = isnan(mu->max_contraction_velocity) ? MUSCLE_V_MAX_PER_L_OPT : mu->max_contraction_velocity;
  int rc = muscle_params_make(mu->name, mu->max_isometric_force, mu->optimal_fiber_length,
                              mu->tendon_slack_length, alpha, vmax, MUSCLE_K_TENDON, p, err);
  if (rc != 0) hl_error_prefix(err, "%s:%d: ", m->file, mu->line);
  return rc;
}
