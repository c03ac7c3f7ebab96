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
 * so_trial_* (so_trial.c) runs the frame-by-frame problem over a motion, as OpenSim's
 * StaticOptimization analysis does, for `hypoload so`.
 *
 * Library code: no printing; failures return < 0 with a message. */
#ifndef HYPOLOAD_SO_H
#define HYPOLOAD_SO_H

#include <stddef.h>

#include "hypoload/data.h"
#include "hypoload/error.h"
#include "hypoload/model.h"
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
  SO_DEGROOTE = 1,         /* muscle.h curves (docs/FORMULATION.md section 1), rigid tendon */
  SO_THELEN = 2            /* Thelen 2003 curves as OpenSim's Thelen2003Muscle (KshapeActive,
                              Af, Flen, fv_linear_extrap_threshold from the muscle, else
                              OpenSim's defaults 0.45, 0.25, 1.4, 0.95), rigid tendon */
} SoMode;

typedef struct SoCurves SoCurves;
/* Compiles the De Groote curves once (NULL with err set on failure). */
SoCurves *so_curves_new(HlError *err);
SoCurves *so_curves_free(SoCurves *c); /* takes NULL, returns NULL */

/* Force along the tendon per unit activation of model muscle k at path length l_mt (m) and
 * lengthening speed v_mt (m/s): F_M0, or F_M0 f_L f_V cos(alpha) with the rigid tendon
 * l_M cos(alpha) = l_mt - l_Ts, l_M sin(alpha) = l_M0 sin(alpha_0), v_M = v_mt cos(alpha).
 * A fibre shorter than 1 % of l_M0 (slack longer than the path) gives 0, as OpenSim's minimum
 * fibre length does. curves may be NULL except for SO_DEGROOTE. Returns HL_OK;
 * SO_UNIT_FORCE_SLACK when the tendon slack length is that long (f_unit = 0, for the caller to
 * warn about); or HL_ERR_INPUT with err (the message naming the model file:line and the muscle)
 * when its parameters are missing or not positive. */
enum { SO_UNIT_FORCE_SLACK = 1 };
int so_muscle_unit_force(const OsimModel *m, int k, SoMode mode, const SoCurves *curves,
                         double l_mt, double v_mt, double *f_unit, HlError *err);

/* ---- a motion, frame by frame (so_trial.c) ------------------------------------------------ */
/* The model's parts that do not change from frame to frame: its muscle paths, their kinematics
 * and (SO_DEGROOTE) the compiled muscle curves. Borrows m and t: they must outlive it. */
typedef struct SoTrial SoTrial;
/* NULL with e set: HL_ERR_INPUT when a path cannot be modelled (e.g. an unsupported wrap
 * surface), HL_ERR_INTERNAL when the path kinematics or the curves cannot be built. */
SoTrial *so_trial_new(const OsimModel *m, const ModelTree *t, SoMode mode, HlError *e);
SoTrial *so_trial_free(SoTrial *s); /* takes NULL, returns NULL */

enum { SO_TRIAL_MAX_LOADS = 64 }; /* external loads plus the body actuators' loads */

/* The motion and the choices of one run. */
typedef struct {
  const char *kin_name;      /* the coordinates' file, for messages */
  const DataReference *kin;  /* the coordinates' splines: one column per coordinate in use */
  const int *kin_has;        /* m->ncoords: 1 when kin has the coordinate (the i-th such
                                coordinate is kin's column i); others stay at their default */
  const double *kin_scale;   /* m->ncoords: factor to SI units (pi/180 for degrees) */
  int nloads;                /* external loads (at most SO_TRIAL_MAX_LOADS / 2) */
  const ModelLoadSpec *loads; /* size nloads */
  /* The external loads at time t: 9 per load (point, force, torque) into ld, which holds
   * 9 * nloads zeros on entry. NULL: no external loads. */
  void (*loads_eval)(double t, double *ld, void *ud);
  void *loads_ud;
  int moment_arms;           /* 0: generalized forces from the path's point forces (as OpenSim);
                                1: -dl/dq (the same except over ellipsoids) */
  double from, to;           /* time range (s); -INFINITY / INFINITY for all */
  int step;                  /* every step-th frame (>= 1); the last frame of the range too */
  const char *compare;       /* NULL, or a reference _activation.sto (or _force.sto) to check */
  int compare_forces;        /* the reference holds forces: controls = F / F_opt */
} SoTrialInput;

/* What a run gives: the controls and forces, and what the caller may want to warn about. */
typedef struct {
  DataTable *act, *frc;      /* controls and forces, one column per actuator, "Static
                                Optimization" layout (_activation, _force); owned */
  int nact, nmus;            /* actuators: muscles first, then coordinate and body actuators */
  const char **names;        /* nact: column names (the model's strings) */
  int *muscle;               /* nmus: the model muscle of actuator i */
  int *slack_frames;         /* nmus: frames where the tendon slack length exceeds the path */
  double *slack_t, *slack_l; /* nmus: the first such frame's time (s) and path length (m) */
  int nshort;                /* frames whose ID forces the actuators cannot meet in bounds */
  double short_max, short_t; /* the largest shortfall (N*m or N) and its time */
  int short_coord;           /* its model coordinate (-1 when none) */
  /* with SoTrialInput.compare: */
  int *ref_missing;          /* nact: 1 when the reference has no such column (taken as 0) */
  int ref_frames;            /* frames matched by time */
  double ref_resid, ref_resid_t; /* largest residual of the reference's controls, its time */
  int ref_resid_coord;       /* its model coordinate (-1 when no constraint rows) */
  double ratio_sum, ratio_min, ratio_max; /* cost sum(x^2) ours / reference over the frames */
  double *diff2, *diff_max;  /* nact: sum of squared and largest control differences */
} SoTrialResult;

/* Static optimisation of every frame of in->kin in [from, to] (OpenSim's grid and step).
 * Returns HL_OK, or a negative code with e set (r keeps what was computed: free it either
 * way): HL_ERR_INPUT (nothing to optimise, no frames in range, a path that cannot be
 * evaluated, bad muscle parameters), HL_ERR_LIMIT (too many loads), HL_ERR_IO (the reference
 * cannot be read), HL_ERR_NUMERIC (a frame with non-finite entries or empty bounds),
 * HL_ERR_NOMEM, HL_ERR_INTERNAL. */
int so_trial_solve(const SoTrial *s, const SoTrialInput *in, SoTrialResult *r, HlError *e);
void so_trial_result_free(SoTrialResult *r);

#endif
