/* so.h: static optimisation as OpenSim's StaticOptimization analysis poses it, frame by frame:
 * minimise the sum of squared actuator controls (activations of muscles, controls of reserve
 * and coordinate actuators) subject to actuator generalized forces = inverse-dynamics forces,
 * with each control in its [min_control, max_control].
 *
 * A muscle's generalized force per unit activation is its moment arm (from the real path)
 * times F_opt: F_M0 in the non-physiological mode (F = a F_M0), or, in the physiological mode,
 * the active fibre force along a rigid tendon at full activation, F_M0 f_L f_V cos(alpha), from
 * the muscle's length and lengthening speed (OpenSim's SO does the same with its muscle's
 * curves; here the De Groote 2016 curves of muscle.h, or Thelen 2003's). Either way the problem
 * of one frame is a strictly convex quadratic programme with box bounds, solved exactly.
 *
 * Library code: no printing; failures return < 0 with a message. */
#ifndef HYPOLOAD_SO_H
#define HYPOLOAD_SO_H

#include <stddef.h>

#include "hypoload/osim.h"

/* ---- one frame: min sum x_i^2  s.t.  A x = b, lo <= x <= hi ------------------------------ */
typedef struct {
  int nact, ndof;
  const double *A;      /* ndof x nact, row-major: generalized force per unit control */
  const double *lo, *hi; /* nact; -INFINITY / INFINITY allowed */
} SoQp;

enum {
  SO_QP_OK = 0,         /* converged: |A x - b| <= 1e-8 (1 + max|b|), usually 1e-12 */
  SO_QP_NOT_MET = 1,    /* the constraints cannot be met within the bounds (or no
                           convergence in 200 Newton steps): x is the closest the bounds allow
                           in the dual's sense; resid says by how much */
  SO_QP_BAD = -1        /* a bound pair with lo > hi, or a non-finite entry */
};

/* Workspace in doubles for so_qp_solve. */
size_t so_qp_work(int nact, int ndof);
/* Solves by Newton's method on the dual (x = clamp(A'lambda / 2, lo, hi) is the minimiser of the
 * Lagrangian for a given lambda; the dual is concave and piecewise quadratic, so the step is
 * exact once the set of bounded controls is right). lambda (ndof) is the warm start on entry
 * (zeros are fine) and the multipliers on exit. resid: max |A x - b| (may be NULL); iters
 * (may be NULL): Newton steps taken. */
int so_qp_solve(const SoQp *p, const double *b, double *lambda, double *x, double *resid,
                int *iters, double *work);

/* ---- muscle force per unit activation ----------------------------------------------------- */
typedef enum {
  SO_NONPHYSIOLOGICAL = 0, /* F = a F_M0 */
  SO_DEGROOTE = 1,         /* muscle.h curves (FORMULATION.md section 1), rigid tendon */
  SO_THELEN = 2            /* Thelen 2003 curves as OpenSim's Thelen2003Muscle (KshapeActive,
                              Af, Flen, fv_linear_extrap_threshold from the muscle, else
                              OpenSim's defaults 0.45, 0.25, 1.4, 0.95), rigid tendon */
} SoMode;

typedef struct SoCurves SoCurves;
/* Compiles the De Groote curves once (NULL with msg on failure). */
SoCurves *so_curves_new(char *msg, size_t msglen);
SoCurves *so_curves_free(SoCurves *c); /* takes NULL, returns NULL */

/* Force along the tendon per unit activation of model muscle k at path length l_mt (m) and
 * lengthening speed v_mt (m/s): F_M0, or F_M0 f_L f_V cos(alpha) with the rigid tendon
 * l_M cos(alpha) = l_mt - l_Ts, l_M sin(alpha) = l_M0 sin(alpha_0), v_M = v_mt cos(alpha).
 * A fibre shorter than 1 % of l_M0 (slack longer than the path) gives 0, as OpenSim's minimum
 * fibre length does. curves may be NULL except for SO_DEGROOTE. Returns 0; 1 when the tendon
 * slack length is that long (f_unit = 0, for the caller to warn about); or -1 with msg naming
 * the muscle when its parameters are missing or not positive. */
int so_muscle_unit_force(const OsimModel *m, int k, SoMode mode, const SoCurves *curves,
                         double l_mt, double v_mt, double *f_unit, char *msg, size_t msglen);

#endif
