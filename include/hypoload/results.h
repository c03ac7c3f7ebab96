/* results.h: the results of a solved study in memory, the post-processing analyses of
 * docs/FORMULATION.md section 9 (peaks, impulses per cycle, body-weight normalisation, mean +- SD,
 * tracking RMSE, reserve rule), and their files: results.json (schema in docs/RESULTS.md) and
 * one OpenSim Storage .sto per trial.
 *
 * Ownership: a Results owns every string and array it points to (its arena); results_free
 * releases all of it. Builders (results_job_add, results_series_set, ...) copy what they are
 * given. Nothing here prints or exits; failures return an HL_* status (< 0) and fill an
 * HlError with "file:line:col: what was expected" when one is given.
 *
 * Units (as stored): time s; angles rad; joint moments N*m (results_analyse_job divides by body
 * mass); GRF and JRF in BW; muscle forces N; activations 0..1. Peaks are signed: the value at
 * the instant of max |x| (spec 9). */
#ifndef HYPOLOAD_RESULTS_H
#define HYPOLOAD_RESULTS_H

#include <stddef.h>

#include "hypoload/error.h"
#include "hypoload/adapt.h"
#include "hypoload/arena.h"

/* Job status (ORDER RESULTS_JOB: names are the JSON strings). */
#define RESULTS_JOB_LIST(X)                                                   \
  X(RESULTS_JOB_CONVERGED, "converged")                                       \
  X(RESULTS_JOB_FAILED, "failed")       /* the solver stopped without converging */ \
  X(RESULTS_JOB_NOT_RUN, "not_run")
typedef enum {
#define RESULTS_JOB_ENUM(name, text) name,
  RESULTS_JOB_LIST(RESULTS_JOB_ENUM)
#undef RESULTS_JOB_ENUM
} ResultsJobStatus;
const char *results_job_status_name(ResultsJobStatus s);
int results_job_status_parse(const char *name); /* -1 if unknown */

#define RESULTS_MAX_JOINTS 8
#define RESULTS_MAX_MUSCLES 8 /* quadriceps muscles (RF, VL, VI, VM); their sum is separate */

typedef struct {
  double mean, sd; /* sample SD (n - 1); 0 for n = 1; NaN for n = 0 */
  size_t n;
} ResultsStat;

typedef struct {
  double peak;    /* signed value at max |x| */
  double impulse; /* integral over the cycle (trapezoidal) */
} ResultsPeakImpulse;

/* The tracking-error limits, one table. Every limit is on the RMS error over the analysed window
 * (none is a peak limit). Hicks JL, Uchida TK, Seth A, Rajagopal A, Delp SL (2015), "Is my model
 * good enough? Best practices for verification and validation of musculoskeletal models and
 * simulations of movement", J Biomech Eng 137(2):020905, asks for an RMS joint-angle error below
 * 2-5 deg and translations below 2 cm. Two rotation limits exist on purpose: the tracking
 * executor and track_result_hicks hold a solution to the strict end (2 deg); a results file
 * whose tracking entry names no threshold is judged by the lenient end (5 deg). GRF and moment
 * limits are this project's defaults: Hicks et al. give no number for them (docs/RESULTS.md).
 * ORDER: name, value, unit, source. */
#define RESULTS_THRESHOLD_LIST(X)                                                              \
  X(RESULTS_RMS_ROTATION_STRICT, 2.0, "deg", "Hicks et al. 2015, strict end of 2-5 deg")      \
  X(RESULTS_RMS_ROTATION, 5.0, "deg", "Hicks et al. 2015, upper end of 2-5 deg")               \
  X(RESULTS_RMS_TRANSLATION, 0.02, "m", "Hicks et al. 2015, below 2 cm")                       \
  X(RESULTS_RMS_GRF, 0.1, "BW", "project default (none in Hicks et al. 2015)")                 \
  X(RESULTS_RMS_MOMENT, 0.25, "N*m/kg", "project default (none in Hicks et al. 2015)")

#define RESULTS_THRESHOLD_CONST(name, value, unit, source) static const double name = value;
RESULTS_THRESHOLD_LIST(RESULTS_THRESHOLD_CONST)
#undef RESULTS_THRESHOLD_CONST

/* The per-job credibility checks' limits, one table (docs/RESULTS.md "Credibility checks").
 * ORDER: name, value, unit, meaning.
 * - A variable within BOUND_MARGIN of its bound range ((z - lb) / (ub - lb)) counts as on it.
 * - Constraint rows are those of the scaled NLP; ROW_WARN is the solver's default tolerance
 *   (IPOPT tol 1e-4, docs/TRACKING.md), ROW_FAIL a hundred times it.
 * - Re-integration (each interval from its mesh-point state with CVODES under the solution's
 *   controls): coordinate errors in deg or m, every other state relative to its bound scale.
 * - DYN_RESIDUAL: max |tau - actuators| at the mesh points, N*m (or N).
 * - MESH_CHANGE: relative change of a reported output on the 2N mesh (issue 22's 5 %). */
#define RESULTS_CHECK_LIST(X)                                                                   \
  X(RESULTS_CHECK_BOUND_MARGIN, 1e-3, "of range", "a variable this close to a bound is on it") \
  X(RESULTS_CHECK_ROW_WARN, 1e-4, "scaled", "constraint violation: warning (solver tol)")      \
  X(RESULTS_CHECK_ROW_FAIL, 1e-2, "scaled", "constraint violation: failure")                   \
  X(RESULTS_CHECK_INTEG_ROT_WARN, 0.1, "deg", "re-integrated rotation error: warning")         \
  X(RESULTS_CHECK_INTEG_ROT_FAIL, 1.0, "deg", "re-integrated rotation error: failure")         \
  X(RESULTS_CHECK_INTEG_TR_WARN, 1e-3, "m", "re-integrated translation error: warning")        \
  X(RESULTS_CHECK_INTEG_TR_FAIL, 1e-2, "m", "re-integrated translation error: failure")        \
  X(RESULTS_CHECK_INTEG_REL_WARN, 0.01, "of scale", "re-integrated other state error: warning") \
  X(RESULTS_CHECK_INTEG_REL_FAIL, 0.1, "of scale", "re-integrated other state error: failure") \
  X(RESULTS_CHECK_DYN_RESIDUAL, 1.0, "N*m", "dynamics residual at the mesh points: warning")   \
  X(RESULTS_CHECK_MESH_CHANGE, 0.05, "relative", "change of an output on the 2N mesh: warning")

#define RESULTS_CHECK_CONST(name, value, unit, meaning) static const double name = value;
RESULTS_CHECK_LIST(RESULTS_CHECK_CONST)
#undef RESULTS_CHECK_CONST

/* A job's traffic light (ORDER RESULTS_LIGHT: names are the JSON strings). */
#define RESULTS_LIGHT_LIST(X)                                     \
  X(RESULTS_LIGHT_NONE, "none")       /* no checks were run */   \
  X(RESULTS_LIGHT_PASS, "pass")                                  \
  X(RESULTS_LIGHT_WARNING, "warning")                            \
  X(RESULTS_LIGHT_FAILURE, "failure")
typedef enum {
#define RESULTS_LIGHT_ENUM(name, text) name,
  RESULTS_LIGHT_LIST(RESULTS_LIGHT_ENUM)
#undef RESULTS_LIGHT_ENUM
} ResultsLight;
const char *results_light_name(ResultsLight l);
int results_light_parse(const char *name); /* -1 if unknown */

/* One finding of a check. Bounds: a variable on (or within the margin of) a bound: name, side
 * "lower" | "upper", count of points, first and last time, the bound's value, warn = 1 when
 * the bound is an assumption (a reserve, a data-derived kinematics bound, a contact parameter's
 * range, a saturated actuator) and 0 when it is a physical limit (zero activation or tendon
 * force, the activation dynamics' rates, a CoP at the heel or toe, no pulling on the ground).
 * Rows: a constraint row: name ("hill vasmed_r"), where = "path" | "collocation" |
 * "continuity" | "periodicity", interval, time t0 (= t1), value = violation (scaled NLP row).
 * Integration: the worst state of a group: name, where = its unit ("rad", "m", "" relative),
 * t0 = time, value = error (rad, m, or relative to the state's scale). */
typedef struct {
  const char *name, *where;
  long interval, count;
  double t0, t1, value;
  int warn;
} ResultsFinding;

/* A job's credibility checks (results_check_light fills light and reason). */
typedef struct {
  int done;                  /* 0: not checked (an older file, a job that did not run) */
  size_t nbounds;            /* variables on a bound, listed (at most RESULTS_CHECK_MAX listed) */
  long bounds_total;         /* distinct (variable, side) pairs on a bound, listed or not */
  ResultsFinding *bounds;
  size_t nrows;              /* worst constraint rows, largest first */
  ResultsFinding *rows;
  size_t ninteg;             /* worst re-integration error per state group */
  ResultsFinding *integ;
  double max_residual;       /* N*m (or N): max |tau - actuators| at the mesh points */
  const char *residual_at;   /* "knee_angle_r at t = 0.5100 s" */
  size_t nmesh;              /* outputs compared on the 2N mesh (none when not run) */
  ResultsFinding *mesh;      /* name = output, value = relative change, t0 = N value, t1 = 2N value, count = 2N */
  double seconds;            /* CPU s of the checks (NaN: unknown); the mesh check's 2N solve: mesh_seconds */
  double mesh_seconds;
  size_t nsens;              /* outputs of the sensitivity re-solves (none when not run): name = output
                                ("knee JRF peak", "knee JRF impulse", "quadriceps peak", "stimulus"),
                                where = the assumption and its change ("tendon_stiffness +20%"),
                                value = relative change, t0 = nominal, t1 = perturbed, count = the
                                re-solve's iterations; a re-solve that failed: name "re-solve",
                                value NaN (docs/RESULTS.md "Sensitivity to the assumptions") */
  ResultsFinding *sens;
  double sens_seconds;       /* CPU s of the sensitivity re-solves (NaN: none) */
  ResultsLight light;
  const char *reason;        /* in words: every reason for the light, "; "-separated */
} ResultsChecks;
#define RESULTS_CHECK_MAX 16

/* Tracking error of one signal. kind: "rotation" (deg), "translation" (m), "grf" (BW),
 * "moment" (N*m/kg). threshold: RMSE limit (RESULTS_THRESHOLD_LIST above); pass = rmse <= threshold. */
typedef struct {
  const char *name, *kind, *unit;
  double rmse, max_error, threshold;
  int pass;
} ResultsTracking;

/* Reserve actuator check of one DOF (spec 10 question 10). */
typedef struct {
  const char *name;
  double peak_reserve; /* N*m, peak |tau_res| */
  double peak_njm;     /* N*m, peak |NJM| of that DOF */
  double limit;        /* max(5 N*m, 0.1 peak_njm) */
  int pass;            /* peak_reserve <= limit */
} ResultsReserve;

/* Per joint of one job (index = Results.joint_names). */
typedef struct {
  ResultsPeakImpulse njm;   /* N*m/kg, N*m*s/kg */
  double njm_impulse_abs;   /* integral |NJM| dt / m, N*m*s/kg (spec 10 question 12) */
  double njm_impulse_raw;   /* integral NJM dt, N*m*s (unnormalised) */
  ResultsPeakImpulse jrf;   /* vertical JRF, compression positive: BW, BW*s */
} ResultsJoint;

/* A time series table for figures: ncols columns of nrows samples, column-major. group is
 * "angle" (rad), "moment" (N*m), "activation", "grf" (BW), "jrf" (BW), "quad" (N), or any
 * other word (kept, not plotted). */
typedef struct {
  size_t nrows, ncols;
  double *time;          /* size nrows, s, strictly increasing */
  const char **names;    /* size ncols */
  const char **groups;   /* size ncols */
  const char **units;    /* size ncols */
  double *data;          /* size nrows*ncols */
} ResultsSeries;

typedef struct {
  const char *name;     /* cost term name ("effort", "track_q", ...) */
  double value;
} ResultsTerm;

/* The marker errors of a trial that started from motion capture (its inverse kinematics). */
typedef struct {
  int present;            /* 1: the trial's coordinates came from IK of its markers */
  long frames, markers;   /* frames solved, marker tasks */
  double rms, max;        /* m: RMS over every marker of every frame; the largest error */
  const char *max_marker; /* the marker of the largest error */
  double max_time;        /* s: its frame */
} ResultsMarkerErrors;

typedef struct {
  const char *subject, *condition, *trial, *guess;
  ResultsJobStatus status;
  int kept;               /* 1: the solution kept for this trial (lower-cost converged guess) */
  int ipopt_status;       /* Ipopt's ApplicationReturnStatus */
  const char *ipopt_message;
  long iterations;
  double solve_time;      /* s */
  const char *message;    /* failure detail (largest constraint violations by name) or "" */
  double cost;
  size_t nterms;
  ResultsTerm *terms;
  double body_mass;       /* kg */
  double t0, t1;          /* s, analysis window [TD1, TD2] */
  size_t ntouchdowns;
  double *touchdowns;     /* s; cycles run between consecutive touchdowns */
  size_t ncycles;
  ResultsPeakImpulse *grf_cycles; /* size ncycles: vertical GRF per cycle, BW and BW*s */
  ResultsPeakImpulse grf;         /* mean over the cycles */
  size_t ntracking;
  ResultsTracking *tracking;
  size_t nreserves;
  ResultsReserve *reserves;
  int tracking_pass, reserves_pass;
  ResultsJoint joints[RESULTS_MAX_JOINTS];
  ResultsPeakImpulse quads[RESULTS_MAX_MUSCLES + 1]; /* [m] per muscle, [nmuscles] their sum: N, N*s */
  ResultsSeries series;
  ResultsChecks check;    /* credibility checks and the traffic light */
  const char *sto;        /* .sto file of this trial, relative to the results file ("" if none) */
  ResultsMarkerErrors marker_errors; /* "marker_errors" in the JSON, only when present */
} ResultsJob;

/* The prescription of one condition under one assumption changed (check.sensitivity). */
typedef struct {
  const char *assumption; /* "threshold +10%", "max_isometric_force -10%" */
  double change;          /* signed relative change of the assumption (0.1, -0.1) */
  double reps;            /* mean repetitions (INFINITY: the target is not reached) */
  long sets;              /* sets per session (-1: none) */
} ResultsSensTry;

/* The band over the assumptions tried (the nominal included): the least and most repetitions
 * and sets per session, and the assumption whose two changes move the repetitions most. */
typedef struct {
  int present;
  double reps_low, reps_high;
  long sets_low, sets_high;
  const char *dominant;   /* "max_isometric_force" ... */
  size_t ntried;
  ResultsSensTry *tried;
} ResultsSensBand;

typedef struct {
  const char *name;       /* "0.17g" */
  double gravity;         /* fraction of Earth's gravity */
  size_t njobs;           /* kept, converged jobs summarised */
  ResultsStat grf_peak, grf_impulse;
  ResultsStat njm_peak[RESULTS_MAX_JOINTS], njm_impulse[RESULTS_MAX_JOINTS];
  ResultsStat jrf_peak[RESULTS_MAX_JOINTS], jrf_impulse[RESULTS_MAX_JOINTS];
  ResultsStat quad_peak[RESULTS_MAX_MUSCLES + 1];
  int has_prescription;
  AdaptPrescription rx;
  ResultsSensBand band;   /* over the assumptions (check.sensitivity); present = 0 when not run */
  size_t nwarnings, nfailures; /* kept jobs whose light is warning / failure (results_summarise) */
} ResultsCondition;

/* A subject scaled by the run (scaled(...) in the study: "scaling" in the JSON, only when a
 * subject was scaled): the factors of the bodies that changed and the static pose's marker
 * errors. */
typedef struct {
  const char *subject;
  const char *model;          /* the generic model file */
  double mass_before, mass_after; /* kg */
  size_t nbodies;             /* bodies whose factors are not 1 1 1 */
  const char **bodies;        /* size nbodies */
  double *factors;            /* 3 per body: X Y Z */
  int placed;                 /* the markers were placed: the static pose's figures follow */
  long markers;
  double rms, max;            /* m */
  const char *max_marker;
} ResultsScaling;

typedef struct Results {
  Arena arena;
  const char *study;
  const char *version;       /* hypoload version that wrote it */
  size_t njoints;
  const char *joint_names[RESULTS_MAX_JOINTS];   /* "hip", "knee", "ankle" */
  size_t nmuscles;
  const char *muscle_names[RESULTS_MAX_MUSCLES]; /* "RF", "VL", "VI", "VM" */
  AdaptParams adapt;          /* the prescription's parameters (law copied into the arena) */
  size_t njobs, cap_jobs;
  ResultsJob *jobs;
  size_t nconditions, cap_conditions;
  ResultsCondition *conditions;
  size_t nscalings;
  ResultsScaling *scalings;   /* arena; see results_scaling_add */
} Results;

/* ---- building ------------------------------------------------------------------------- */
Results *results_new(const char *study);
Results *results_free(Results *r);
/* Copies s into r's arena ("" for NULL); NULL when out of memory. */
const char *results_strdup(Results *r, const char *s);
int results_set_joints(Results *r, const char *const *names, size_t n);
int results_set_muscles(Results *r, const char *const *names, size_t n);
/* A zeroed job with the given labels (copied); NULL when out of memory. The pointer stays
 * valid until the next results_job_add. */
ResultsJob *results_job_add(Results *r, const char *subject, const char *condition,
                            const char *trial, const char *guess);
/* A zeroed scaling entry with room for nbodies bodies (strings copied by the caller with
 * results_strdup); NULL when out of memory. Valid until the next results_scaling_add. */
ResultsScaling *results_scaling_add(Results *r, const char *subject, size_t nbodies);
/* Condition by name; created (gravity given) when absent. NULL when out of memory. */
ResultsCondition *results_condition_get(Results *r, const char *name, double gravity);
/* Copies the series table into the job. */
int results_series_set(Results *r, ResultsJob *j, size_t nrows, const double *time, size_t ncols,
                       const char *const *names, const char *const *groups,
                       const char *const *units, const double *data);
int results_terms_set(Results *r, ResultsJob *j, const ResultsTerm *terms, size_t n);
int results_touchdowns_set(Results *r, ResultsJob *j, const double *td, size_t n);
int results_tracking_set(Results *r, ResultsJob *j, const ResultsTracking *t, size_t n);
int results_reserves_set(Results *r, ResultsJob *j, const ResultsReserve *v, size_t n);
/* Copies n findings (strings too) into one of the job's check lists (&j->check.bounds, ...). */
int results_findings_set(Results *r, ResultsFinding **dst, size_t *ndst, const ResultsFinding *f, size_t n);
/* Copies src's checks into j (of r). */
int results_checks_copy(Results *r, ResultsJob *j, const ResultsChecks *src);
/* Column index in the series with this group and name, or -1. */
long results_series_find(const ResultsSeries *s, const char *group, const char *name);

/* ---- analyses (pure post-processing; spec section 9) ------------------------------------- */
/* RMSE and max |sim - ref| over n samples. */
void results_rmse(const double *sim, const double *ref, size_t n, double *rmse, double *max_err);
/* Signed peak (value at max |x|) and trapezoidal integral of the piecewise-linear signal over
 * [a, b] (clipped to [t0, t_{n-1}]; interior ends interpolated). Needs n >= 2 and a < b. */
int results_peak_impulse(const double *t, const double *x, size_t n, double a, double b,
                         ResultsPeakImpulse *out);
/* Integral of |x| over [a, b], with the zero crossings located inside segments. */
double results_abs_integral(const double *t, const double *x, size_t n, double a, double b);
/* Peak and impulse per cycle between consecutive touchdowns: ntd - 1 cycles into out. */
int results_cycles(const double *t, const double *x, size_t n, const double *td, size_t ntd,
                   ResultsPeakImpulse *out);
/* Mean and sample SD of x[0..n-1] (NaN entries skipped). */
ResultsStat results_stat(const double *x, size_t n);
/* Reserve rule: pass if peak_reserve <= max(5 N*m, 0.1 peak_njm). Fills limit and pass. */
void results_reserve_check(ResultsReserve *r);
/* Tracking threshold (RMSE limit) for a signal kind; NaN for an unknown kind. */
double results_tracking_threshold(const char *kind);
/* Body-weight normalisation: x / (mass * 9.81) (BW); per-kg: x / mass. */
double results_to_bw(double newtons, double mass);
double results_per_kg(double value, double mass);
/* Resamples column c of the series over [a, b] onto npts points (0..100 % of the cycle). */
int results_series_cycle(const ResultsSeries *s, size_t c, double a, double b, size_t npts,
                         double *out);

/* Fills a job's analyses from its series: GRF per cycle (group "grf", the column named
 * "vertical" or the first), joint NJM (group "moment", names = joint names; per kg using
 * body_mass), JRF (group "jrf"), quadriceps (group "quad", names = muscle names) and their
 * sum, over [t0, t1]; and tracking_pass / reserves_pass from the job's tables. */
int results_analyse_job(Results *r, ResultsJob *j, HlError *err);
/* The job's traffic light and its reason in words, from its checks, its status, tracking_pass
 * and reserves_pass (RESULTS_CHECK_LIST's limits): failure when the solve did not converge, a
 * constraint row or a re-integration error is over its failure limit; warning when any limit
 * is passed (an assumption's bound active, tracking or reserves failing, a row over the
 * solver's tolerance, a dynamics residual, an output changing on the 2N mesh); pass otherwise.
 * Does nothing when check.done is 0. results_analyse_job calls it. */
int results_check_light(Results *r, ResultsJob *j);
/* Marks, per trial (subject, condition, trial), the converged guess of lowest cost as kept
 * (docs/FORMULATION.md 6: both guesses solved, the lower-cost converged solution kept); clears kept
 * elsewhere. A trial with no converged guess keeps none. */
void results_select_kept(Results *r);
/* Recomputes every condition's mean +- SD over its kept, converged jobs (prescriptions kept). */
int results_summarise(Results *r);

/* ---- files ------------------------------------------------------------------------------- */
/* results.json, written to a temporary file beside path then renamed over it. */
int results_write_json(const Results *r, const char *path, HlError *err);
int results_read_json(const char *path, Results **out, HlError *err);
/* Same, from memory (name used in messages). */
int results_parse_json(const char *name, const char *text, size_t len, Results **out,
                       HlError *err);
/* The job's series as an OpenSim Storage file, columns "group.name", SI units (angles in
 * rad, inDegrees=no, so no force column is taken for an angle). */
int results_write_sto(const ResultsJob *j, const char *path, HlError *err);

#endif
