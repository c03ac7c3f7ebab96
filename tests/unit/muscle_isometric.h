/* muscle_isometric.h: test helper: a Hill muscle (muscle.h) held isometric, for the bundled
 * models' maximum joint moment checks: the normalised active fibre force-length value, the
 * normalised tendon force of the compliant-tendon equilibrium and a muscle's active moment.
 * Include after <cmocka.h>. */
#ifndef MUSCLE_ISOMETRIC_H
#define MUSCLE_ISOMETRIC_H

#include <math.h>

#include "hypoload/muscle.h"
#include "hypoload/osim.h"
#include "hypoload/sx.h"

/* f_L of the active fibre at normalised length lm_norm (muscle_curve_active_length). */
static inline double active_fl(double lm_norm) {
  SxGraph *g = sx_graph_new();
  assert_non_null(g);
  Sx f = muscle_curve_active_length(sx_num(g, lm_norm));
  double v = NAN;
  assert_true(sx_is_const(f, &v));
  sx_graph_free(g);
  return v;
}

/* Normalised tendon force of a muscle at activation a (1 or 0) held isometric at path length
 * lmt: the root of muscle_hill's Hill-equilibrium residual with zero velocities (compliant
 * tendon), by bisection. */
static inline double isometric_ft(const MuscleParams *p, double lmt, double a) {
  double lo = 0, hi = 3;
  for (int it = 0; it < 60; it++) {
    double mid = 0.5 * (lo + hi);
    SxGraph *g = sx_graph_new();
    assert_non_null(g);
    MuscleIn in = {sx_num(g, a), sx_num(g, mid), sx_num(g, 0), sx_num(g, lmt), sx_num(g, 0)};
    MuscleOut out;
    muscle_hill(p, &in, &out);
    double r = NAN;
    assert_true(sx_is_const(out.hill, &r));
    sx_graph_free(g);
    if (!isfinite(r)) r = -1; /* fibre shorter than its pennation width: too much tendon force */
    if (r > 0) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

/* Active isometric moment (N m) of model muscle mi at path length lmt with moment arm r: F_max
 * times the active part (a = 1 minus a = 0) of the compliant-tendon equilibrium force times r. */
static inline double isometric_active_moment(const OsimModel *m, int mi, double lmt, double r) {
  MuscleParams p;
  HlError he = {0};
  if (muscle_params_from_osim(m, mi, &p, &he) != 0) fail_msg("%s", he.msg);
  return p.f_max * (isometric_ft(&p, lmt, 1.0) - isometric_ft(&p, lmt, 0.0)) * r;
}

#endif
