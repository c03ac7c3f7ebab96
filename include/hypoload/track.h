/* track.h: the data-tracking optimal control problem of docs/FORMULATION.md section 6 for one trial.
 *
 * A TrackSpec says what to solve: the model, which coordinates are unactuated (residual = 0),
 * torque-actuated (a_tau * T_max) or muscle-driven, the references of one trial (data.h), how
 * the ground reaction enters, body-weight support, weights, scale factors, mesh and solver.
 * track_solve() builds the problem on the OCP layer (ocp.h) with implicit skeletal dynamics
 * from model_id (model.h), solves it from the data-informed and the zero/bound guess, keeps the
 * lower-cost converged solution and post-processes it into a TrackResult.
 *
 * Variables (this version; see docs/TRACKING.md for what is not yet in):
 *   states    q, qdot (ncoords each), a_tau (one per actuated coordinate)
 *   controls  qddot (ncoords), e_tau (one per actuated coordinate), u_GRF (3 per GRF load when
 *             grf_mode = TRACK_GRF_CONTROL)
 * and, with muscles (track_spec_add_muscles):
 *   states    a, F~_T (one each per muscle)
 *   controls  da/dt, dF~_T/dt (one each per muscle), tau_res (one per muscle-driven coordinate)
 * Without muscles, a muscle-driven coordinate gets a torque actuator instead. With contact
 * spheres (grf_mode = TRACK_GRF_CONTACT):
 *   controls  u_GRF (3 per GRF load), with u_GRF = sum of that foot's sphere forces
 *   parameters K, c (shared), sphere centres (3 per sphere that mirrors none) */
#ifndef HYPOLOAD_TRACK_H
#define HYPOLOAD_TRACK_H

#include <stddef.h>

#include "hypoload/contact.h"
#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/muscle.h"
#include "hypoload/nlp.h"
#include "hypoload/ocp.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"
#include "hypoload/plan.h"

/* default TrackSpec.fn_smooth: width (rad, or m for a translational coordinate) over which the
 * knots of the model's spline transform functions are smoothed in the NLP (docs/TRACKING.md
 * "Spline knots") */
#define TRACK_FN_SMOOTH 0.005

enum { TRACK_MAX_LOADS = 8, TRACK_MAX_SPHERES = 32 };
#define TRACK_CONTACT_K 1e6 /* N/m^2: the spheres' stiffness K, initial guess (paper and code) */
#define TRACK_STANCE_N DATA_STANCE_N /* N: vertical GRF above which a foot counts as in contact
                                        (stance.threshold's default; data.h's one value) */

typedef enum {
  TRACK_UNACTUATED = 0, /* residual generalized force = 0 (pelvis) */
  TRACK_TORQUE = 1,     /* tau = a_tau * T_max */
  TRACK_MUSCLE = 2,     /* muscle moments + reserve (now: actuator, see above) */
  TRACK_COUPLED = 3     /* the dependent coordinate of an enforced CoordinateCouplerConstraint:
                           q = s f(q_indep) in the kinematics, its generalized force carried by
                           the independent coordinate's row (docs/TRACKING.md "Coupled
                           coordinates"); its own variables are held at 0 */
} TrackRole;

typedef enum {
  TRACK_GRF_DATA = 0,    /* measured GRF applied as known external loads at the measured CoP */
  TRACK_GRF_CONTROL = 1, /* u_GRF controls at the measured CoP, tracked to the measured GRF */
  TRACK_GRF_CONTACT = 2, /* contact spheres: their forces in the ID, u_GRF = sum of the sphere
                            forces of each foot (per GRF load), u_GRF tracked (docs/FORMULATION.md 6.4.4) */
} TrackGrfMode;

/* One smooth Hunt-Crossley contact sphere (docs/FORMULATION.md 3) fixed to a body. The foot it
 * belongs to (the GRF load whose u_GRF sums its force) is the first GRF load whose body is the
 * sphere's body or one of its ancestors; a sphere without one still loads the model. */
typedef struct {
  int body;
  double centre[3]; /* m, body frame: the initial guess when centres are parameters */
  double radius;    /* m (fixed; the paper's 0.02) */
  int mirror;       /* >= 0: shares sphere `mirror`'s centre parameters with z negated (left
                       foot mirrors the right, docs/FORMULATION.md 6.2); -1: its own */
} TrackSphere;

/* One measured ground reaction: forces at column prefix force_id + x/y/z (ground, N), applied
 * at point_id + x/y/z (ground, m), free torque torque_id + x/y/z (may be NULL or ""). */
typedef struct {
  int body;
  const char *force_id, *point_id, *torque_id;
} TrackGrf;

/* TrackSpec.solver.guesses: which initial guesses are solved (docs/FORMULATION.md 6.7) */
enum { TRACK_GUESS_DATA = 1 << 0, /* data-informed */
       TRACK_GUESS_ZERO = 1 << 1, /* zero (clipped into the bounds) */
       TRACK_GUESS_BOTH = TRACK_GUESS_DATA | TRACK_GUESS_ZERO };
/* TrackSpec.contact.free: which contact parameters are static NLP parameters */
enum { TRACK_FREE_KC = 1 << 0,      /* the stiffness K and damping c (shared by every sphere) */
       TRACK_FREE_CENTRES = 1 << 1, /* the sphere centres */
       TRACK_FREE_ALL = TRACK_FREE_KC | TRACK_FREE_CENTRES };

/* transcription and solver */
enum { TRACK_NO_MATCHING_COORDS = 16 }; /* solver.permuting_scaling = -1: off from this size */
typedef struct {
  int N, degree;            /* 50, 3 */
  int quadrature;           /* OcpQuadrature of the Lagrange cost: OCP_QUAD_MESH (mesh-point
                               values times h, the paper's code; default) or OCP_QUAD_RADAU */
  double tol;               /* 1e-4 */
  int max_iter;             /* 10000 */
  int lbfgs;                /* 1: IPOPT's limited-memory (L-BFGS) Hessian, the paper's choice; 0
                               (default): the exact Hessian of the OCP layer (docs/TRACKING.md) */
  int lbfgs_history;        /* L-BFGS: IPOPT's limited_memory_max_history (pairs kept); 0: IPOPT's
                               default, 6, which the cowburn2024 protocol keeps */
  int print_level;          /* IPOPT print level (0) */
  int permuting_scaling;    /* MUMPS's permuting scaling (IPOPT's mumps_permuting_scaling, 0..7);
                               -1 (default): 0 (off) for models of TRACK_NO_MATCHING_COORDS or
                               more coordinates, where it made the factorizations 1.9 times
                               cheaper, else IPOPT's 7 (docs/PERFORMANCE.md "Where a 3-D
                               iteration goes") */
  double max_wall_s;        /* per solve; <= 0 none */
  int guesses;              /* TRACK_GUESS_* bits (TRACK_GUESS_BOTH) */
  int codegen;              /* 1: compile the point functions with the C compiler */
  const NlpOption *ipopt_options; /* extra IPOPT options after the defaults (override them) */
  int n_ipopt_options;
  NlpProgressFn progress;   /* called once per IPOPT iteration of every solve; may be NULL */
  void *progress_ud;
  const struct TrackResult *warm; /* non-NULL: one solve from this result's solution (any mesh:
                               each state from the collocation polynomial of the result's interval,
                               each control its piecewise-constant value, its parameters), instead
                               of the guesses; its guess is reported. That solve uses the exact
                               Hessian whatever lbfgs says, and IPOPT's mu_init and bound_push,
                               bound_frac TRACK_WARM_* (ipopt_options still override them) */
} TrackSolver;
/* IPOPT's barrier start and bound push of a warm-started solve (docs/PERFORMANCE.md "Mesh check") */
#define TRACK_WARM_MU_INIT "1e-5"
#define TRACK_WARM_BOUND_PUSH "1e-6"

/* contact spheres (used when grf_mode = TRACK_GRF_CONTACT; track_spec_defaults takes them
 * from the model's markers named contact_sphere*, track_spec_foot_layout from the paper) */
typedef struct {
  int nspheres;
  TrackSphere sphere[TRACK_MAX_SPHERES];
  double k, c;              /* initial guesses (fixed values when not free): 1e6 N/m^2, 2 s/m */
  double k_bounds[2];       /* N/m^2, [1e5, 1e7] (OPEN 8) */
  double c_bounds[2];       /* s/m, [0.5, 5] */
  double centre_bound;      /* m, +- around each initial centre in x, y, z (0.025) */
  int free;                 /* TRACK_FREE_* bits (TRACK_FREE_ALL) */
  ContactConsts consts;     /* friction and smoothing constants (contact_default_consts) */
} TrackContact;

/* prescribed contact phases (grf_mode TRACK_GRF_CONTROL; used by synth): in a mesh interval
 * whose measured vertical force at the midpoint exceeds threshold (a contact interval) the
 * load's u_GRF is free (vertical >= 0) and the foot's heel sphere (x, y) and toe sphere (y)
 * centres are held, at both mesh points of the interval, where the reference kinematics put
 * them at its midpoint (ground frame); in every other interval the load's u_GRF is 0. The heel
 * and toe are the two spheres of the foot farthest apart (the lower x in the body frame is the
 * heel). docs/TRACKING.md "Prescribed contact phases".
 * With contact spheres (grf_mode TRACK_GRF_CONTACT): prescribed flight instead. In an interval
 * that is no contact interval and follows none (the reference force is at most threshold at its
 * midpoint and at the midpoint before), the heel and toe sphere centres are at least their
 * radius plus flight_clearance above the ground (y = 0) at its mesh points; in contact the
 * spheres' forces act freely and nothing holds the foot. */
typedef struct {
  int lock;                 /* 0 (default) off */
  double threshold;         /* N (TRACK_STANCE_N) */
  double flight_clearance;  /* m (0.005) */
  int flight_margin;        /* mesh points this many intervals from a contact interval are free too (0) */
} TrackStance;

/* periodicity (docs/TRACKING.md "Periodicity"): boundary constraints x(t1) = x(t0) for every
 * state (q, qdot, torque activations, muscle activations and tendon forces), except the values
 * (not the speeds) of the coordinates with free[c] set, e.g. a forward translation that
 * advances every cycle. The states at t1 are those of the last collocation point (no path
 * constraint holds there, so periodicity is what ties them). */
typedef struct {
  int on;                   /* 0 (default) off */
  unsigned char *free;      /* size model->ncoords, all 0 by track_spec_defaults */
} TrackPeriodicity;

/* muscles (track_spec_add_muscles; n = 0: muscle-driven coordinates torque-driven) */
typedef struct {
  int n;
  int *index;               /* n: model muscle indices */
  MuscleParams *mp;         /* per muscle */
  PathSurrogate *sur;       /* per muscle: length, velocity, moment arms on the model q */
  double *effort_w;         /* P_V per muscle, percent of the summed volume */
  double k_tendon;          /* > 0: k_T of every muscle (plan muscle.tendon_stiffness); 0: 35 */
  double v_max_rel;         /* > 0: v_max = v_max_rel l_M0 per muscle (plan); 0: the model's */
} TrackMuscles;

typedef struct {
  /* model and trial (borrowed; they must outlive the solve) */
  const OsimModel *model;
  const DataTrial *trial;
  double t0, t1;            /* simulated window, s (default: the trial's crop window) */
  /* actuation, per model coordinate (size model->ncoords, filled by track_spec_defaults) */
  TrackRole *role;
  double *tmax;             /* N m (N for translations) per actuated coordinate; default 150 */
  double tau_act;           /* torque actuator time constant, s (0.035) */
  /* ground reaction and support */
  TrackGrfMode grf_mode;
  int ngrf;
  TrackGrf grf[TRACK_MAX_LOADS];
  int support_body;         /* body receiving the vertical support force at its COM; -1 none */
  double gravity;           /* m/s^2, along -y (9.81) */
  double fn_smooth;         /* knot smoothing of the model's spline transform functions in the
                               dynamics (ModelTree.fn_smooth), rad or m; TRACK_FN_SMOOTH (docs/TRACKING.md
                               "Spline knots"); 0 = OpenSim's splines exactly */
  TrackContact contact;
  TrackStance stance;
  TrackPeriodicity periodicity;
  double bound_floor[3];    /* least range of q, qdot, qddot for the bounds of 6.5 (a coordinate the
                               reference holds constant gets [v - f - 0.1|v|, v + f + 0.1|v|]);
                               1e-3 each (rad or m, per s, per s^2) */
  /* cost weights and scale factors (docs/FORMULATION.md 6.3) */
  double w1, w2, w3;        /* 0.01, 1, 10 */
  double s_rot, s_tr, s_tau;/* 2 deg in rad, 0.02 m, 28.6 N m */
  double s_grf_h, s_grf_v;  /* 5.1 N, 50 N */
  double s_res;             /* 2 N m */
  double w_act;             /* weight of sum a_tau^2 for pure torque actuators (w2) */
  double acc_weight;        /* multiplies the built-in accelerations term (1; the predictive hop
                               of synth raises it: a regulariser, Falisse et al. 2019) */
  double res_bound;         /* |reserve| bound, N m (50) */
  TrackSolver solver;
  TrackMuscles muscles;
  /* a study's problem block (borrowed): when it has cost terms, their sum (track_expr.h) is the
   * Lagrange integrand instead of the built-in cost above (w_act sum a_tau^2 is still added);
   * its constraints become path constraints. NULL: the built-in cost. */
  const HlProblem *problem;
  Arena arena;              /* owns role/tmax */
} TrackSpec;

/* 1 when a model marker marks a contact sphere (its name starts with "contact_sphere"):
 * track_spec_defaults puts a sphere there. */
int track_is_sphere_marker(const char *marker_name);

/* Defaults of the paper (cowburn2024) for model m and trial tr: coordinates whose name starts
 * with "pelvis" unactuated, every other coordinate TRACK_MUSCLE when the model has muscles
 * spanning it, else TRACK_TORQUE; GRF as controls from the trial's columns named like
 * OpenSim's ("ground_force_v*" -> the right calcaneus, "1_ground_force_v*" -> the left), or
 * from an ExternalLoads file via track_spec_set_loads. Returns 0 or < 0 (err says). */
int track_spec_defaults(TrackSpec *s, const OsimModel *m, const DataTrial *tr, HlError *err);
/* GRF loads from an OpenSim ExternalLoads description (bodies by name). */
int track_spec_set_loads(TrackSpec *s, const OsimExternalLoads *L, HlError *err);
/* Replaces the spheres by the paper's layout (contact_foot_layout, radius 0.02 m) on every
 * foot whose calcn_<side>/toes_<side> bodies the model has (a missing toes body puts its two
 * spheres on calcn at the same centres); the left foot mirrors the right's parameters when both
 * exist. Sets grf_mode = TRACK_GRF_CONTACT. Returns the number of spheres, or < 0 (err). */
int track_spec_foot_layout(TrackSpec *s, HlError *err);
void track_spec_free(TrackSpec *s);
/* Every model muscle spanning a TRACK_MUSCLE coordinate: parameters from the .osim
 * (muscle_params_from_osim), polynomial surrogates fitted over the muscle-driven coordinates
 * (n_samples poses inside the trial's range widened by the bounds rule of 6.5; 0 = 5000) and
 * effort weights P_V (muscle_strength_scale for Rajagopal names; otherwise volume taken
 * proportional to F_M0 l_M0, see docs/TRACKING.md). Returns 0 or < 0 (err says). */
int track_spec_add_muscles(TrackSpec *s, int n_samples, HlError *err);
/* The subject's muscle_strength = by_volume(specific_tension = sigma) (docs/FORMULATION.md section 7):
 * after track_spec_add_muscles, every muscle's F_M0 becomes sigma * V / l_M0, V from Handsfield
 * et al. 2014's volume fractions of the subject's total volume (height m, mass kg; sigma in Pa).
 * The effort weights do not change. Returns 0, or < 0 with err naming a muscle that has no
 * volume fraction (a Rajagopal-style name is needed) or a non-positive value. */
int track_spec_strength_by_volume(TrackSpec *s, double height, double mass, double specific_tension, HlError *err);
/* A lab's inverse dynamics of the spec's trial (docs/FORMULATION.md 6.1): the net generalised forces
 * tau (nt x ncoords, N m / N, row-major) at times t of the trial's reference kinematics (q, qdot,
 * qddot of its pipeline's splines: the paper's 6 Hz filter for cowburn2024) under gravity, the
 * spec's GRF loads as measured (the force at the measured centre of pressure with the free
 * torque, whatever grf_mode says) and the support force, vertical at the support body's mass
 * centre. Nothing is optimised. Returns 0 or < 0 (err says: a missing column, a load without
 * its identifiers). */
int track_reference_id(const TrackSpec *s, size_t nt, const double *t, double *tau, HlError *err);
/* The inverse dynamics both track_reference_id and `hypoload id` evaluate: the net generalised
 * forces tau (nt x ncoords, row-major) of tree's model at nt samples of q, qd, qdd (nt x ncoords
 * each, row-major) under gravity (3, ground) and nl loads placed as ls says (model_id_func_new),
 * loads nt x 9 nl (per load: point, force, torque; non-NULL). Returns 0 or < 0 (err: the ID
 * function's message, or out of memory). */
int track_id_eval(const ModelTree *tree, int nl, const ModelLoadSpec *ls, const double *gravity, size_t nt,
                  const double *q, const double *qd, const double *qdd, const double *loads, double *tau, HlError *err);
/* Maps the plan's problem block problem (index) onto s: mesh, degree, guesses, solver, gravity,
 * muscle and torque-actuator constants, the reserve bound, and s->problem (its cost terms and
 * constraints, compiled when the problem is built); gravity and the support body from the
 * condition when cond >= 0. Fields the plan lacks keep their values; a field the builder fixes
 * must have the fixed value; an unknown or ill-typed field is an error naming the study file,
 * line and column (docs/TRACKING.md "Plan mapping"). The muscle constants reach the muscles
 * whether track_spec_add_muscles comes before or after; contact.radius applies to the spheres
 * s has, so call it after track_spec_foot_layout. The plan must outlive s. */
int track_spec_from_plan(TrackSpec *s, const HlPlan *p, int problem, int cond, HlError *err);

/* ---- credibility checks of the kept solution (track_check.c, docs/RESULTS.md) ------------- */
enum { TRACK_CHECK_MAX = 16, TRACK_CHECK_ROWS = 5 };
typedef struct {
  char name[96];     /* variable or row ("reserve_hip_flexion_r", "hill vasmed_r") */
  char where[16];    /* bounds: "lower" | "upper"; rows: "path" | "collocation" | "continuity" |
                        "periodicity"; integration: the unit ("rad", "m", "" relative) */
  int interval;      /* rows: mesh interval */
  long count;        /* bounds: state or control points on the bound */
  double t0, t1;     /* s: first and last time (rows, integration: the time) */
  double value;      /* bounds: the bound; rows: violation (scaled); integration: the error */
  int warn;          /* bounds: 1 an assumption's bound, 0 a physical limit */
} TrackFinding;

typedef struct {
  int done;
  int nbounds, bounds_total; /* listed (assumptions first, then by count) and distinct pairs */
  TrackFinding bound[TRACK_CHECK_MAX];
  int nrows;
  TrackFinding row[TRACK_CHECK_ROWS];
  int ninteg;                /* worst per group: rotations, translations, speeds, other states */
  TrackFinding integ[4];
  double cpu_s;              /* process CPU seconds the checks took */
} TrackCheck;

/* ---- result ------------------------------------------------------------------------------ */
typedef struct TrackResult {
  int status;            /* NlpStatus of the kept solve */
  char message[1600];
  int guess;             /* 0 data-informed, 1 zero */
  double obj[2];         /* final cost per guess (NAN when not run) */
  int nlp_status[2], iters[2];
  /* per guess, the solve's own status (NlpResult.status: IPOPT's return mapped to an NlpStatus)
   * and its message with detail; 0 and "" when the guess was not run. results.json's
   * ipopt_status and ipopt_message of the kept guess. */
  int ipopt_status[2];
  char ipopt_message[2][512];
  double solve_s[2], build_s;
  double eval_s[2];      /* part of solve_s spent evaluating the NLP's functions */
  double cpu_s[2], eval_cpu_s[2]; /* the same as process CPU time */
  int N, nt, ncoords;    /* nt = N mesh points reported (k = 0..N-1); the window's end t1 is
                            not, no path constraint holds there (docs/TRACKING.md "Result") */
  double *t;             /* nt */
  double *q, *qd, *qdd;  /* nt x ncoords (row-major) */
  double *q_ref;         /* nt x ncoords */
  double *tau;           /* nt x ncoords: net generalized forces from the solution's ID */
  double *tau_ref;       /* nt x ncoords: experimental ID (NAN when absent) */
  double *act;           /* nt x ncoords: actuator torque: a_tau T_max, or muscles + reserve */
  double *residual;      /* nt x ncoords: tau - actuator (should be ~0) */
  double *grf, *grf_ref; /* nt x 3 ngrf */
  int ngrf, njoints;
  double *jrf;           /* nt x 6 njoints: joint reaction on child at M origin, ground */
  double *jrf_point;     /* nt x 3 njoints: that point (the child-side joint origin) in ground, m;
                            NAN without muscles (the ID function gives no point) */
  double *rmse;          /* ncoords: tracking RMSE (rad / m) */
  double *rmse_tau;      /* ncoords: NJM RMSE vs experiment (N m) */
  int nmuscles;
  double *a, *ft;        /* nt x nmuscles: activation, normalised tendon force */
  double *f_tendon, *f_active, *f_passive; /* nt x nmuscles, N (fibre forces along the fibre) */
  double *reserve;       /* nt x ncoords: reserve torque (0 where none) */
  double *muscle_moment; /* nt x ncoords: sum of muscle moments */
  /* contact (grf_mode TRACK_GRF_CONTACT; otherwise nspheres = 0 and the arrays NULL) */
  int nspheres;
  double *grf_spheres;   /* nt x 3 ngrf: sum of the sphere forces of each foot, N (= grf) */
  double *cop;           /* nt x 3 ngrf: centre of pressure on y = 0 (x, 0, z), m; NAN when the
                            foot's vertical force is below 1 N */
  double *sphere_force;  /* nt x 3 nspheres: force on the body, ground, N */
  double contact_k, contact_c; /* solved K (N/m^2) and c (s/m) */
  double *sphere_centre; /* 3 nspheres: solved centres, body frame, m */
  double max_residual;   /* max |tau - actuator| over mesh points */
  double x0_periodic_err;/* periodic: max |x(t1) - x(t0)| over the constrained states (unscaled:
                            rad, m, per s, activations, normalised tendon force); NAN otherwise */
  double *x_end;         /* states at t1 (nx: q, qdot, a_tau, a, F~_T), x_start at t0 */
  double *x_start;
  int nx;
  char worst[128];       /* name of the worst dynamics residual ("pelvis_tx at t=0.51") */
  /* cost terms of the kept solution, each integrated with the objective's quadrature, so that
   * they add up to obj[guess]: a study's cost.NAME terms (named NAME, in the problem's order)
   * plus "torque_activation" when the problem has torque actuators, or the built-in cost's ten
   * components (docs/TRACKING.md "Result") */
  int nterms;
  const char **term_name; /* nterms */
  double *term;          /* nterms */
  TrackCheck check;      /* bounds, worst rows, re-integration of the kept solution */
  /* the kept solution itself, for a warm start (TrackSolver.warm): states at the N d + 1 state
   * points, controls per interval (at its start time), parameters */
  int sol_npts, sol_nu, sol_np;
  double *sol_t, *sol_x, *sol_u, *sol_p; /* npts, npts x nx, N x nu, np */
  Arena arena;
} TrackResult;

/* track_solve's information code (positive, not a failure): every solve ended without converging;
 * the result holds the better attempt. */
enum { TRACK_NOT_CONVERGED = 2 };

/* Builds, solves (both guesses as spec->solver.guesses says) and post-processes. Returns 0 when a
 * solve converged (res->status = NLP_CONVERGED or acceptable), TRACK_NOT_CONVERGED when none did
 * (res holds the better attempt and message names IPOPT's status and the largest violation), or a
 * negative HL_ERR_* code on bad input (err says). */
int track_solve(const TrackSpec *s, TrackResult *res, HlError *err);
void track_result_free(TrackResult *r);
/* Builds s's NLP as track_solve does and evaluates its objective at npts points drawn uniformly
 * inside the variable bounds (reproducible from seed; an unbounded side is taken 1 from the
 * other, or [-1, 1]). For tests and diagnostics. obj: size npts. Returns 0 or < 0 (err). */
int track_objective_sample(const TrackSpec *s, int npts, unsigned seed, double *obj, HlError *err);

/* The transcribed problem that track_solve solves, for inspection (derivative checks,
 * benchmarks): its OCP (and through ocp_nlp the NLP), the guesses, and where its path blocks
 * sit. */
typedef struct TrackProblem TrackProblem;
int track_problem_new(const TrackSpec *s, TrackProblem **out, HlError *err);
TrackProblem *track_problem_free(TrackProblem *P); /* takes NULL, returns NULL */
OcpProblem *track_problem_ocp(TrackProblem *P);
/* guess 0 data-informed, 1 zero: the scaled NLP variable vector z (size nlp_n). Returns 0. */
int track_problem_guess(TrackProblem *P, int guess, double *z);
/* First NLP row and row count of path block `block` ("dynamics", "hill", "activation",
 * "contact", "constraints": the problem block's, "stance") in interval k, or of the boundary
 * block "periodic" (after every interval's rows, k ignored); -1 when the problem has no such
 * block. */
int track_problem_rows(const TrackProblem *P, const char *block, int k, int *count);
/* The solution in OpenSim's layouts, into folder dir (docs/RESULTS.md "OpenSim files"): motion.mot
 * (time and every coordinate by its model name, rotations in degrees, inDegrees=yes),
 * states_opensim.sto (OpenSim 4 state paths /jointset/<joint>/<coordinate>/value and /speed,
 * /forceset/<muscle>/activation and /normalized_tendon_force; SI, inDegrees=no) and, with
 * actuators, forces.sto (ForceReporter's "ModelForces": each muscle's tendon force by the
 * muscle's name, then <coordinate>_reserve or <coordinate>_actuator) and, with muscles,
 * joint_reaction_loads.sto (JointReaction's "Joint Reaction Loads": per joint
 * <joint>_on_<child>_in_ground_fx, fy, fz, mx, my, mz, px, py, pz). Mesh points k = 0..N-1.
 * Returns 0 or < 0 (err: the file that could not be written). */
int track_write_opensim(const TrackSpec *s, const TrackResult *r, const char *dir, HlError *err);
/* ---- sensitivity to the model's assumptions (track_sens.c, docs/RESULTS.md) --------------- */
typedef enum {
  TRACK_SENS_F_MAX,     /* every muscle's maximal isometric force F_M0 (= the specific tension) */
  TRACK_SENS_K_TENDON,  /* every muscle's tendon stiffness k_T */
  TRACK_SENS_K_CONTACT  /* the contact spheres' stiffness K (held, with c, at the solved values) */
} TrackSensParam;
/* track_sens_spec's information code: the job has no such assumption (no muscles, no spheres). */
enum { TRACK_SENS_NOT_APPLICABLE = 1 };
typedef struct {
  TrackSpec spec;     /* s with the assumption changed, warm-started from `warm` (borrows s's arrays) */
  TrackResult warm;   /* a view of r's solution (borrowed arrays; never track_result_free it) */
  MuscleParams *mp;   /* owned copy of the muscles' parameters when they changed */
} TrackSens;
/* The spec of s (solved as r, a converged result of s) with one assumption multiplied by
 * (1 + change), warm-started from r's solution on the same mesh: track_solve(&out->spec, ...).
 * A change of 0 is the kept problem again (its re-solve returns the kept solution). Contact
 * stiffness: K = (1 + change) K_solved and c = c_solved become constants. Returns 0,
 * TRACK_SENS_NOT_APPLICABLE, or < 0 (err). s and r must outlive out; track_sens_free(out). */
int track_sens_spec(const TrackSpec *s, const TrackResult *r, TrackSensParam param, double change, TrackSens *out,
                    HlError *err);
void track_sens_free(TrackSens *t);

/* Hicks et al. 2015 thresholds: RMSE of rotations <= 2 deg, translations <= 2 cm; returns the
 * number of coordinates over their threshold. */
int track_result_hicks(const TrackResult *r, const OsimModel *m);

#endif
