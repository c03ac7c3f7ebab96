/* adapt.h: muscle adaptation (Wisdom et al. 2015, Eq. 5 of Cowburn et al. 2024), its calibration
 * to DeFreitas et al. 2011, and exercise prescriptions (repetitions, sets per session).
 *
 * The state is c = CSA/CSA_0, the muscle cross-sectional area normalised by its baseline. One
 * repetition of an exercise is a sampled force curve F(t) (force normalised by the one-repetition
 * maximum, for the quadriceps: summed fibre force over summed maximum isometric force), read as
 * piecewise linear between samples. Adaptation laws (a small registry, below) give dc/dt while
 * exercising and between sessions; the ODE is integrated with CVODES repetition by repetition,
 * and the number of repetitions that reaches a target gain is found by CVODES root finding.
 *
 * Ownership: every function reads its inputs and copies nothing it keeps; results are written
 * into caller-provided structs. Nothing here prints or exits; failures return an AdaptStatus
 * (< 0) and, where a message buffer is given, a sentence saying what was wrong.
 * Units: seconds for time and stimulus (integral of normalised force), cm^2 for absolute CSA. */
#ifndef HYPOLOAD_ADAPT_H
#define HYPOLOAD_ADAPT_H

#include <stddef.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"

#define ADAPT_SECONDS_PER_DAY 86400.0

/* ---- status codes (ORDER: one list; adapt_status_name reads it) --------------------------
 * Positive codes are results (the target was not reached, no growth); failures are the error
 * module's HL_ERR_* codes under the adaptation's names, so an HlError carries them as is. */
#define ADAPT_STATUS_LIST(X)                                                            \
  X(ADAPT_OK, HL_OK, "ok")                                                              \
  X(ADAPT_NOT_REACHED, 1, "target not reached within the allowed repetitions")          \
  X(ADAPT_NO_STIMULUS, 2, "the force never exceeds the threshold: no growth")           \
  X(ADAPT_BAD_INPUT, HL_ERR_INPUT, "invalid input")                                     \
  X(ADAPT_UNREACHABLE, HL_ERR_LIMIT, "the target gain lies beyond what the law can reach") \
  X(ADAPT_UNKNOWN_LAW, HL_ERR_REF, "unknown adaptation law")                            \
  X(ADAPT_INTEGRATOR_FAILED, HL_ERR_NUMERIC, "the ODE integrator failed")               \
  X(ADAPT_OPTIMIZER_FAILED, HL_ERR_SOLVER, "the calibration optimiser failed")          \
  X(ADAPT_NO_MEMORY, HL_ERR_NOMEM, "out of memory")

#define ADAPT_STATUS_ENUM(name, value, text) name = value,
typedef enum { ADAPT_STATUS_LIST(ADAPT_STATUS_ENUM) } AdaptStatus;
#undef ADAPT_STATUS_ENUM

const char *adapt_status_name(int status);    /* "ADAPT_OK" ... */
const char *adapt_status_message(int status); /* "ok" ... */

/* ---- parameters ------------------------------------------------------------------------- */
typedef struct {
  const char *law;         /* registry name; NULL means "wisdom2015" */
  /* growth, Eq. 5: dc/dt = (1/tau) ((c_max - c)/(c_max - 1))^delta (F - F0) while F > F0 */
  double tau;              /* s (per unit normalised force) */
  double delta;            /* saturation exponent, >= 0 */
  double c_max;            /* CSA^max / CSA_0, > 1 */
  double threshold;        /* F0, fraction of 1RM (0.2) */
  double target;           /* fractional gain to reach (0.0337 = +3.37 %) */
  /* disuse (law "wisdom2015_disuse" only): between sessions dc/dt = -k (c - floor) for c > floor */
  double disuse_rate;      /* k, 1/day; 0 reproduces the paper */
  double disuse_floor;     /* normalised CSA the muscle decays towards (1 = baseline) */
  double baseline_csa;     /* CSA_0, cm^2 (for reporting absolute gains) */
  /* prescription */
  int reps_per_set;        /* 12 */
  int sessions_per_week;   /* 3 */
  double weeks;            /* horizon in which the target is to be reached: 1 week in the paper */
  double set_rest;         /* s of rest between sets (feasibility only) */
  double session_budget;   /* s a session may last (feasibility only) */
  double max_reps;         /* give up after this many repetitions (ADAPT_NOT_REACHED) */
} AdaptParams;

/* The paper's defaults (wisdom2015.study): tau from the paper-anchored calibration of the
 * reference hop of docs/FORMULATION.md 8.6 (316.3175 s), delta 33.5798916775, c_max 2, F0 0.2,
 * target 3.37 %, no disuse, 144.6 cm^2, 12 reps, 3 sessions/week, 1 week, 60 s set rest,
 * 3600 s budget, 1e5 max reps. */
void adapt_params_default(AdaptParams *p);
/* Checks ranges and the law's own conditions; writes a message naming the bad field. */
int adapt_params_check(const AdaptParams *p, HlError *err);

/* ---- one repetition: a sampled force curve ---------------------------------------------- */
typedef struct {
  const double *t; /* size n, strictly increasing, s */
  const double *f; /* size n, normalised force */
  size_t n;        /* >= 2 */
} AdaptCurve;

int adapt_curve_check(const AdaptCurve *c, HlError *err);
/* Exact integral of (F - F0)+ over the piecewise-linear curve (threshold crossings located
 * inside segments): the stimulus S of one repetition, s. */
double adapt_curve_stimulus(const AdaptCurve *c, double threshold);
/* The same integral from the first sample to local time tl (s after the first sample). */
double adapt_curve_stimulus_until(const AdaptCurve *c, double threshold, double tl);
double adapt_curve_duration(const AdaptCurve *c);
double adapt_curve_peak(const AdaptCurve *c);

/* The synthetic hop of docs/FORMULATION.md 8.6, generalised: F = peak sin(pi t / contact) for
 * 0 <= t <= contact, 0 until cycle; n >= 3 samples on a uniform grid (plus the end of contact
 * as a sample). Writes t[n], f[n]; returns the curve over them. The reference 1 g hop is
 * peak 0.7, contact 0.3 s, cycle 0.5 s (stimulus 0.0791849575 s at F0 = 0.2). */
AdaptCurve adapt_synthetic_hop(double *t, double *f, size_t n, double peak, double contact, double cycle);

/* ---- adaptation laws (registry) -----------------------------------------------------------
 * A law is a const AdaptLaw in its own file src/adapt_law_<name>.c, listed once in ADAPT_LAWS
 * (src/adapt_law.c). Interface:
 *   rate(p, c, f)      dc/dt while exercising at normalised force f (1/s); also used with
 *                      f = 0 for the rest between sets. Must be finite.
 *   rest_rate(p, c)    dc/dt between sessions (1/s), or NULL if the law has no rest term.
 *   rest_active(p)     whether rest_rate is non-zero for these parameters (NULL: never).
 *   check(p, err)      law-specific parameter checks (NULL: none); ADAPT_OK or < 0.
 *   c_of_stimulus(p,s) optional closed form: c after stimulus s delivered from c = 1 without
 *                      rest (NULL if none). Used to skip hopeless integrations (more than
 *                      max_reps needed), by the calibration when no rest term is active, and
 *                      by tests; never to count repetitions.
 * rate must be 1/tau-homogeneous (rate(tau) = rate(1)/tau): the paper-anchored calibration
 * scales tau. */
typedef struct AdaptLaw {
  const char *name;
  const char *summary;
  double (*rate)(const AdaptParams *p, double c, double f);
  double (*rest_rate)(const AdaptParams *p, double c);
  int (*rest_active)(const AdaptParams *p);
  int (*check)(const AdaptParams *p, HlError *err);
  double (*c_of_stimulus)(const AdaptParams *p, double sigma);
} AdaptLaw;

const AdaptLaw *adapt_law_find(const char *name); /* NULL name -> default law; NULL if unknown */
/* Whether law, with p's parameters, loses CSA between sessions (a rest term is active): then
 * the prescription is not a pure function of the total stimulus. */
int adapt_rest_is_active(const AdaptLaw *law, const AdaptParams *p);
size_t adapt_law_count(void);
const AdaptLaw *adapt_law_at(size_t i);

/* Closed forms of docs/FORMULATION.md 8.3 for Eq. 5 (any delta >= 0): c after stimulus sigma from c = 1,
 * and the stimulus sigma* that reaches c = 1 + target (INFINITY if unreachable). */
double adapt_wisdom_c(double tau, double delta, double c_max, double sigma);
double adapt_wisdom_sigma(double tau, double delta, double c_max, double target);

/* ---- integration -------------------------------------------------------------------------- */
typedef struct {
  long reps_per_session;   /* <= 0: one unbroken series (no rest terms at all) */
  long reps_per_set;       /* > 0: sessions are sets of this many, set_rest s apart */
  double set_rest;         /* s between sets, relaxed (F = 0) */
  long max_sessions;       /* sessions simulated at most (ignored for an unbroken series) */
  double session_interval; /* s from the start of one session to the start of the next */
  int stop_at_target;      /* 1: stop when c reaches 1 + target (root finding) */
  double *c_session;       /* optional, size max_sessions: c at the end of each session */
} AdaptSchedule;

typedef struct {
  int reached;      /* the target was reached */
  double reps;      /* repetitions done; fractional at the target: complete reps + the share of
                       the last repetition's stimulus spent before the target was crossed */
  double sessions;  /* sessions done, fractional likewise (0 for an unbroken series) */
  double c_final;   /* c when the integration stopped */
  double t_final;   /* s of simulated time (exercise and rest) */
  long steps;       /* CVODES internal steps, summed */
  long rhs_evals;   /* right-hand-side evaluations, summed */
} AdaptRun;

/* Integrates the law over the schedule from c = 1 (CVODES, Adams, rtol 1e-9 on c - 1). Returns
 * ADAPT_OK, ADAPT_NOT_REACHED (stop_at_target and p->max_reps or the sessions ran out),
 * ADAPT_NO_STIMULUS (the curve never exceeds the threshold and the target was asked for) or
 * < 0. Repetitions follow each other without pause inside a set. */
int adapt_simulate(const AdaptParams *p, const AdaptCurve *rep, const AdaptSchedule *s,
                   AdaptRun *out, HlError *err);

/* Repetitions of one curve, done in one unbroken series, that reach the target.
 * *reps = INFINITY with ADAPT_NO_STIMULUS when the curve never exceeds the threshold. */
int adapt_reps_to_target(const AdaptParams *p, const AdaptCurve *rep, double *reps,
                         HlError *err);

/* ---- prescription for one condition (several hops) ------------------------------------------ */
typedef struct {
  size_t n_hops;
  double reps_mean, reps_sd;  /* sample SD (n - 1); 0 for one hop; INFINITY if any hop is */
  double stimulus_mean;       /* s per repetition */
  double rep_duration;        /* s, mean duration of one repetition */
  long sets_per_session;      /* ceil(mean reps / (reps_per_set * sessions in the horizon));
                                 with an active rest term, the least number whose simulated
                                 program brings the hops' mean c to the target; -1 if none */
  long sessions;              /* sessions in the horizon (sessions_per_week * weeks) */
  long weekly_sets;           /* sets_per_session * sessions_per_week */
  long weekly_reps;           /* weekly_sets * reps_per_set */
  double session_time;        /* s: sets * reps * rep_duration + (sets - 1) * set_rest */
  int feasible;               /* session_time <= session_budget and target reachable */
  double c_end;               /* c after the prescribed program (simulated) */
  int status;                 /* what adapt_prescribe returned (ADAPT_OK, NO_STIMULUS, NOT_REACHED) */
} AdaptPrescription;

/* reps_out (optional, size n_hops) receives each hop's repetitions. */
/* The paper's rule, sets per session = ceil(reps / (reps_per_set x sessions)), at least 1
 * (counts within 1e-4 of a set boundary are not rounded up); -1 for a non-finite count.
 * adapt_prescribe uses it; the report applies it to the ends of the band over hops. */
long adapt_sets_for(const AdaptParams *p, long sessions, double reps);
int adapt_prescribe(const AdaptParams *p, const AdaptCurve *hops, size_t n_hops,
                    AdaptPrescription *out, double *reps_out, HlError *err);
/* One plain-language line, e.g. "Feasible: 17 sets of 12 per session (3 sessions) take about
 * 17.7 min each, within the 60 min budget." Always NUL-terminates buf. */
void adapt_feasibility_line(const AdaptParams *p, const AdaptPrescription *rx, char *buf,
                            size_t size);

/* ---- calibration to a training study (DeFreitas et al. 2011) -------------------------------- */
typedef struct {
  double sessions;   /* sessions completed when measured */
  double gain;       /* fractional CSA gain (0.0346) */
  double gain_abs;   /* cm^2 (5.0); <= 0 if not reported */
} AdaptFact;

typedef struct {
  const AdaptFact *facts;
  size_t n_facts;
  double session_interval;  /* s between sessions (7/3 days for 3 a week) */
  int fit_c_max;            /* 0: c_max fixed at p->c_max (default, as the spec) */
  int use_ode;              /* 1: CVODES forward model even where the law has a closed form */
  int rest_in_calibration;  /* 0 (default): fit with disuse_rate = 0 (the study was on Earth) */
  /* stimulus assumption for one training session (docs/FORMULATION.md 8.4, OPEN 9) */
  enum { ADAPT_STIM_ANCHORED, ADAPT_STIM_PROTOCOL } stimulus;
  /* anchored: the mean repetitions of these hops (the paper's 1 g hops) equal anchor_reps */
  const AdaptCurve *anchor_hops;
  size_t n_anchor_hops;
  double anchor_reps;       /* 252 */
  /* protocol: sigma_s = sets * reps * (force - F0) * rep_time */
  double proto_sets, proto_reps, proto_force, proto_rep_time; /* 6, 12, 0.8, 2 s */
} AdaptCalibSetup;

void adapt_calib_default(AdaptCalibSetup *s); /* DeFreitas 2011 facts, anchored, no hops */
/* The DeFreitas 2011 facts of docs/FORMULATION.md 8.4 (static storage, 2 entries). */
const AdaptFact *adapt_defreitas2011(size_t *n);

typedef struct {
  double tau_per_session;   /* tau / sigma_s (dimensionless) */
  double delta, c_max, baseline_csa;
  double sessions_to_target;/* n*: sessions of the study to reach the target (root finding) */
  double sigma_session;     /* s, stimulus of one study session under the assumption */
  double sigma_target;      /* s, n* x sigma_session */
  double tau;               /* s */
  double residual[8];       /* per fact: model gain - fact gain (fraction) */
  double residual_abs[8];   /* per fact: model cm^2 - fact cm^2 (0 if not reported) */
  double objective;         /* sum of squared relative residuals of the gains at the optimum */
  int evaluations;          /* objective evaluations */
} AdaptCalibResult;

/* Fits tau/sigma_s and delta (and c_max if asked) to the facts' fractional gains with NLopt
 * (BOBYQA in ln tau, delta; least squares of relative residuals; a few starts in delta), the
 * baseline CSA to their absolute gains (linear least squares), then sets sigma_s from the
 * stimulus assumption. p gives the law, c_max, threshold and target. *fitted = p with tau,
 * delta, c_max and baseline replaced. */
int adapt_calibrate(const AdaptParams *p, const AdaptCalibSetup *s, AdaptCalibResult *res,
                    AdaptParams *fitted, HlError *err);

/* ---- sensitivity of the prescription to the calibration's assumptions ----------------------- */
typedef struct {
  char name[48];        /* "c_max (CSAmax/CSA0)", "gain after 2 sessions", ... */
  double base;          /* the assumption's value */
  double factor;        /* 0.8, 1 or 1.2 */
  double reps_mean[8];  /* per condition */
  long sets[8];         /* per condition */
} AdaptSensRow;

/* For each assumption (c_max, each fact's gain, target, threshold, stimulus anchor or session
 * stimulus) at factors 0.8 and 1.2, recalibrates and prescribes each condition (a condition =
 * an array of hops). adapt_sensitivity_rows(s) is the number of assumptions; rows must hold
 * 1 + 2 * that many entries; row 0 is the baseline. n_cond <= 8. */
size_t adapt_sensitivity_rows(const AdaptCalibSetup *s);
int adapt_sensitivity(const AdaptParams *p, const AdaptCalibSetup *s,
                      const AdaptCurve *const *conditions, const size_t *n_hops, size_t n_cond,
                      AdaptSensRow *rows, HlError *err);

#endif
