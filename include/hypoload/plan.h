/* plan.h: the study plan — what a study file evaluates to, and what the solver modules consume.
 *
 * A plan is read-only once built and lives in its study's arena (lang_study_free releases it).
 * Every number is in SI units (angles in rad, gravity in m/s^2, stress in Pa, fractions as
 * fractions: 3.37 % is 0.0337). Every block keeps, besides the typed fields the solver uses
 * today, all its fields as written (`fields`, already type- and unit-checked), so fields that
 * later modules need are already there.
 *
 * Jobs are subject x condition x trial x guess, each trial solved with its condition's problem. */
#ifndef HYPOLOAD_PLAN_H
#define HYPOLOAD_PLAN_H

#include <stddef.h>
#include <stdint.h>

#include "hypoload/arena.h"
#include "hypoload/error.h" /* HlLoc */

/* Exponents of the SI base dimensions, ORDER: m kg s A K mol cd. */
enum { HL_DIM_M, HL_DIM_KG, HL_DIM_S, HL_DIM_A, HL_DIM_K, HL_DIM_MOL, HL_DIM_CD, HL_NDIM };
typedef struct { int8_t e[HL_NDIM]; } HlDim;


/* ---- generic values: every block field as written -------------------------------------- */
typedef enum {
  HL_PV_NUM,   /* num (SI) with dim; unit = display unit as written, NULL = SI */
  HL_PV_BOOL,  /* boolean */
  HL_PV_STR,   /* str */
  HL_PV_LIST,  /* n items */
  HL_PV_REC,   /* n fields: keys[i] = items[i]; kind_tag = block kind or 0 */
  HL_PV_EXPR,  /* expr: symbolic expression tree */
  HL_PV_FUNC,  /* a function (kept by name only; not callable from C) */
} HlPValKind;

typedef struct HlExpr HlExpr;
typedef struct HlPVal HlPVal;
struct HlPVal {
  HlPValKind kind;
  double num;          /* HL_PV_NUM: value in SI */
  HlDim dim;           /* HL_PV_NUM */
  const char *unit;    /* HL_PV_NUM: display unit ("deg", "N/cm^2"), NULL = SI */
  double unit_factor;  /* SI value of one display unit (1 when unit is NULL) */
  int boolean;         /* HL_PV_BOOL */
  const char *str;     /* HL_PV_STR; HL_PV_FUNC: function name; HL_PV_REC: type tag or NULL
                          ("vertical_force", "motion_files", "osim", "subject", ...) */
  size_t n;            /* HL_PV_LIST, HL_PV_REC: number of items */
  HlPVal *items;       /* size n */
  const char **keys;   /* HL_PV_REC: size n, in definition order */
  HlLoc *locs;         /* HL_PV_REC: size n, where each field was set */
  const HlExpr *expr;  /* HL_PV_EXPR */
};
const HlPVal *plan_field(const HlPVal *rec, const char *key); /* NULL if absent or not a record */
/* The field at a dotted path of nested records ("surrogate.samples"), or NULL. */
const HlPVal *plan_field_path(const HlPVal *rec, const char *path);
/* Where the field at a dotted path was set, or NULL (absent, or no locations recorded). */
const HlLoc *plan_field_loc(const HlPVal *rec, const char *path);

/* ---- symbolic expressions (problem cost terms and constraints) --------------------------- */
/* X(name, "spelling", arity) — arity -1: n-ary; quantities take one argument (see HlExpr). */
#define HL_EXPR_OPS(X)                 \
  X(CONST, "const", 0)                 \
  X(INDEX, "index", 0)                 \
  X(Q, "q", 0)                         \
  X(QDOT, "qdot", 0)                   \
  X(QDDOT, "qddot", 0)                 \
  X(Q_REF, "q_ref", 0)                 \
  X(QDOT_REF, "qdot_ref", 0)           \
  X(ACTIVATION, "activation", 0)       \
  X(ACTIVATION_DOT, "activation_dot", 0) \
  X(TENDON_FORCE, "tendon_force", 0)   \
  X(TENDON_FORCE_NORM, "tendon_force_norm", 0) \
  X(TENDON_FORCE_NORM_DOT, "tendon_force_norm_dot", 0) \
  X(GRF, "grf", 0)                     \
  X(GRF_REF, "grf_ref", 0)             \
  X(MOMENT, "moment", 0)               \
  X(MOMENT_REF, "moment_ref", 0)       \
  X(RESERVE, "reserve", 0)             \
  X(VOLUME_FRACTION, "volume_fraction", 0) \
  X(NEG, "neg", 1)                     \
  X(ABS, "abs", 1)                     \
  X(SQRT, "sqrt", 1)                   \
  X(EXP, "exp", 1)                     \
  X(LOG, "log", 1)                     \
  X(SIN, "sin", 1)                     \
  X(COS, "cos", 1)                     \
  X(INTEGRAL, "integral", 1)           \
  X(BOUND_SCALE, "bound_scale", 1)     \
  X(SUM, "sum", 1)                     \
  X(ADD, "+", 2)                       \
  X(SUB, "-", 2)                       \
  X(MUL, "*", 2)                       \
  X(DIV, "/", 2)                       \
  X(POW, "^", 2)                       \
  X(MIN, "min", 2)                     \
  X(MAX, "max", 2)                     \
  X(LE, "<=", 2)                       \
  X(GE, ">=", 2)                       \
  X(EQ, "==", 2)                       \
  X(ADDN, "sum_of", -1)

typedef enum {
#define HL_EXPR_ENUM(name, spelling, arity) HL_EX_##name,
  HL_EXPR_OPS(HL_EXPR_ENUM)
#undef HL_EXPR_ENUM
  HL_EX_COUNT
} HlExprOp;

/* The sets a symbolic sum can run over (the model fills them in at solve time). */
#define HL_SETS(X)                                     \
  X(NONE, "none")                                      \
  X(MUSCLES, "muscles")                                \
  X(COORDINATES, "coordinates")                        \
  X(ROTATIONS, "rotations")                            \
  X(TRANSLATIONS, "translations")                      \
  X(NON_PELVIS, "non_pelvis_coordinates")              \
  X(GRF_COMPONENTS, "grf_components")                  \
  X(RESERVES, "reserves")

typedef enum {
#define HL_SET_ENUM(name, spelling) HL_SET_##name,
  HL_SETS(HL_SET_ENUM)
#undef HL_SET_ENUM
  HL_SET_COUNT
} HlSetKind;

/* One node. Quantities (HL_EX_Q .. HL_EX_VOLUME_FRACTION) name what they read by exactly one of:
 * name (a coordinate or muscle name), index (0-based: grf component 0..5, reserve j) or var
 * (> 0: the bound variable of an enclosing HL_EX_SUM with that var). Indices are 0-based like
 * list indices: grf(0..5) = right AP, vertical, ML, then left AP, vertical, ML.
 * HL_EX_BOUND_SCALE(x): max(|lower|, |upper|) of the bounds of the variable x (known at solve time). */
struct HlExpr {
  HlExprOp op;
  HlDim dim;              /* dimension of the node's value */
  double value;           /* HL_EX_CONST: SI value */
  const char *unit;       /* HL_EX_CONST: display unit as written ("deg"), NULL = SI */
  double unit_factor;     /* HL_EX_CONST: SI value of one display unit */
  const char *name;       /* quantity argument, or NULL */
  int index;              /* quantity argument (0-based), or -1 when name or var is used */
  int var;                /* HL_EX_INDEX and quantities: bound variable id; HL_EX_SUM: the id it binds */
  HlSetKind set;          /* HL_EX_SUM: the set; HL_SET_NONE otherwise */
  const char *var_name;   /* HL_EX_SUM, HL_EX_INDEX: the name written (`m`) */
  uint32_t nargs;         /* operands */
  const HlExpr **args;    /* size nargs */
  HlLoc loc;              /* where it was written */
  uint32_t height;        /* 1 for leaves (bounded by the interpreter, so walks may recurse) */
};
const char *plan_expr_op_name(HlExprOp op);
/* 1 when e or any operand below it is an op node (e.g. HL_EX_INTEGRAL, HL_EX_MOMENT_REF). */
int plan_expr_has_op(const HlExpr *e, HlExprOp op);
const char *plan_set_name(HlSetKind set);

/* ---- declarations ---------------------------------------------------------------------- */
/* ORDER: keywords.h declaration kinds. */
typedef enum {
  HL_BLOCK_NONE, HL_BLOCK_SUBJECT, HL_BLOCK_MODEL, HL_BLOCK_CONDITION, HL_BLOCK_TRIALS,
  HL_BLOCK_PROBLEM, HL_BLOCK_ADAPTATION, HL_BLOCK_REPORT
} HlBlockKind;

typedef enum { HL_MODEL_OSIM, HL_MODEL_BUNDLED } HlModelKind;

/* scaled(...) (a subject's model): measure(pairs, bodies, axes) of `measurements` */
typedef struct {
  const char *name;       /* its key in the record */
  const char **markers;   /* 2 per pair */
  size_t npairs;
  const char **bodies;    /* size nbodies */
  size_t nbodies;
  int axis[3];            /* 1: the measurement sets the bodies' X, Y, Z factor */
  HlLoc loc;
} HlMeasurement;

typedef struct {          /* `factors`: a body's manual factors */
  const char *body;
  double s[3];            /* X Y Z */
  HlLoc loc;
} HlScaleFactor;

/* The generic model (the HlModel's source) fitted to its subject from a static trial (issue 21;
 * the subject's mass is the scaled model's mass). Files are resolved like a model's osim path;
 * NULL when not given. */
typedef struct {
  const char *static_trial; HlLoc static_loc;  /* the static .trc */
  const char *setup;        HlLoc setup_loc;   /* an OpenSim ScaleTool setup */
  const char *marker_set;   HlLoc marker_set_loc; /* a MarkerSet put on the generic model */
  HlMeasurement *measurements; size_t nmeasurements; /* replace the setup's when given */
  HlScaleFactor *factors; size_t nfactors;     /* applied after the measurements */
  double time[2];           /* s; NaN NaN: the setup's time ranges, else the whole trial */
  int place_markers;        /* 1, 0; -1 not written (the setup's MarkerPlacer; without a setup:
                               yes when there is a static trial) */
  HlLoc loc;                /* the scaled(...) call */
} HlScaling;

typedef struct {
  const char *name;
  HlModelKind kind;
  const char *path;       /* HL_MODEL_OSIM: as written; */
  const char *resolved;   /* the .osim file: HL_MODEL_OSIM relative to the study file's directory,
                             HL_MODEL_BUNDLED <stdlib>/models/<name>.osim */
  const HlPVal *fields;
  HlLoc loc;
  const HlScaling *scaling; /* scaled(...): this source is the generic model, to be scaled to its
                               subject before use (trials.h trials_scale); NULL otherwise */
} HlModel;

typedef struct {
  const char *name;
  double mass;             /* kg */
  double height;           /* m, NaN if not given */
  int model;               /* index in plan models, -1 if none */
  double specific_tension; /* Pa, by_volume(specific_tension = ...); NaN if not given */
  const HlPVal *fields;
  HlLoc loc;
} HlSubject;

typedef enum { HL_SUPPORT_NONE, HL_SUPPORT_VERTICAL_FORCE } HlSupportKind;
typedef struct {
  HlSupportKind kind;
  const char *body;  /* body the force acts on ("pelvis") */
  double force;      /* N, upward */
} HlSupport;

typedef enum { HL_CROP_NONE, HL_CROP_TOUCHDOWN_TO_TOUCHDOWN } HlCropKind;
typedef struct {
  HlCropKind kind;
  double before;     /* s before the first touchdown */
  double after;      /* s after the second touchdown */
  const char *foot;  /* "right" or "left" */
} HlCrop;

typedef struct {
  const char *name;       /* file stem of the motion ("hop_0.17g_01") or the pattern */
  const char *motion;     /* path as resolved (relative to the study file's directory) */
  const char *grf;        /* ground reaction file, or NULL */
  HlCrop crop;
  int condition;          /* index in plan conditions */
  int matched;            /* 1: the file exists; 0: an unexpanded pattern or missing file */
  HlLoc loc;
  int markers;            /* 1: from motion_capture(...): motion is a marker file (.trc) that
                             inverse kinematics turns into the coordinates (trials.h) */
  const char *ik_setup;   /* motion_capture's `ik`: an OpenSim IK setup (resolved like motion),
                             or NULL: every model marker in the .trc, weight 1 */
  HlLoc ik_loc;           /* where `ik` was written (the call's place when absent) */
} HlTrial;

typedef struct {
  const char *name;
  double gravity;         /* m/s^2 */
  HlSupport support;
  size_t first_trial, ntrials; /* plan trials [first_trial, first_trial + ntrials) */
  int problem;            /* index in plan problems: the `problem` field, else the last problem
                             declared; -1 when the study has no problem */
  const HlPVal *fields;
  HlLoc loc;
} HlCondition;

typedef struct {
  const char *name;       /* path under `cost` ("effort", "tracking.q") */
  const HlExpr *expr;
  HlLoc loc;
} HlCostTerm;

typedef struct {
  const char *name;       /* path under `constraints` */
  const HlExpr *expr;     /* an HL_EX_LE / HL_EX_GE / HL_EX_EQ node */
  HlLoc loc;
} HlConstraint;

typedef struct {
  const char *name;
  int mesh;               /* mesh intervals */
  int degree;             /* collocation degree */
  const char *scheme;     /* "radau" */
  const char **guesses;   /* size nguesses: "data_informed", "zero" */
  size_t nguesses;
  HlCostTerm *costs;      /* size ncosts, definition order */
  size_t ncosts;
  HlConstraint *constraints; /* size nconstraints */
  size_t nconstraints;
  double tol;             /* solver tolerance; NaN: solver default */
  int max_iter;           /* 0: solver default */
  const HlPVal *fields;
  HlLoc loc;
} HlProblem;

typedef struct {
  const char *name;
  const char *model;      /* adaptation model ("wisdom2015") or NULL */
  const char **muscles;   /* size nmuscles */
  size_t nmuscles;
  double threshold;       /* fraction of F0 (0.2) */
  double target;          /* fraction (0.0337) */
  int reps_per_set;
  int sessions_per_week;
  const HlPVal *fields;
  HlLoc loc;
} HlAdaptation;

typedef enum { HL_REPORT_TABLE, HL_REPORT_FIGURE, HL_REPORT_PRESCRIPTION } HlReportItemKind;
typedef struct {
  HlReportItemKind kind;
  const char *what;       /* table: "grf" "moments" "joint_reactions" ...; figure: "curves";
                             prescription: the adaptation block's name */
  const char **args;      /* size nargs: joints, statistics, series, as written */
  size_t nargs;
  const char *by;         /* "condition", "subject", "trial", or NULL */
  HlLoc loc;
} HlReportItem;

typedef struct {
  const char *name;
  HlReportItem *items;    /* size nitems */
  size_t nitems;
  const HlPVal *fields;   /* `field = value` lines of the block */
  HlLoc loc;
} HlReport;

typedef struct {
  int subject, condition, trial, problem; /* indices into the plan arrays */
  const char *guess;      /* one of the problem's guesses */
  const char *key;        /* "P01/0.17 g/hop_0.17g_01/tracking/data": unique, stable */
} HlJob;

typedef struct {
  const char *file;       /* the study file */
  HlSubject *subjects;       size_t nsubjects;
  HlModel *models;           size_t nmodels;
  HlCondition *conditions;   size_t nconditions;
  HlTrial *trials;           size_t ntrials;
  HlProblem *problems;       size_t nproblems;
  HlAdaptation *adaptations; size_t nadaptations;
  HlReport *reports;         size_t nreports;
  HlJob *jobs;               size_t njobs; /* none from lang: the runner expands them */
  const char **ik_stages; /* none from lang: the runner's folders holding a marker trial's IK for a
                             subject (index subject * ntrials + trial; NULL entries and a NULL
                             array: none), which trials_ik reads instead of solving (trials.h) */
  const HlPVal *globals;  /* top-level `let` bindings of the study file (numbers, strings...) */
} HlPlan;

/* ---- typed field reading (plan_fields.c) ----
 * A consumer lists the fields of a block it reads; plan_read_fields fills each out pointer with
 * the typed value (or the default when the field is absent and optional) and stops at the first
 * problem with HL_ERR_INPUT and a message at the field's place ("'tau' must be a time (e.g.
 * 60 s), found a plain number"), or at block_loc for a missing required field. */
typedef enum {
  PLAN_FIELD_NUM,  /* out: double *, in SI; dim checked; range [lo, hi] when lo < hi */
  PLAN_FIELD_INT,  /* out: int *, a plain whole number; range [lo, hi] when lo < hi */
  PLAN_FIELD_BOOL, /* out: int * (0 or 1) */
  PLAN_FIELD_STR,  /* out: const char ** (default dflt_str) */
  PLAN_FIELD_STRS, /* out: const HlPVal ** (a list whose items are strings; NULL when absent) */
  PLAN_FIELD_REC,  /* out: const HlPVal ** (a record; NULL when absent) */
} PlanFieldKind;
typedef struct {
  const char *name;     /* field name or dotted path ("calibration.mode") */
  PlanFieldKind kind;
  HlDim dim;            /* PLAN_FIELD_NUM: the dimension wanted (all zero: plain) */
  int required;         /* absent: an error; else the default is stored */
  double dflt;          /* NUM, INT, BOOL default */
  const char *dflt_str; /* STR default */
  double lo, hi;        /* NUM, INT: allowed range when lo < hi */
  const char *what;     /* what the message calls the wanted value (NULL: from the kind/dim) */
  void *out;
} PlanField;
int plan_read_fields(const HlPVal *rec, HlLoc block_loc, const char *block, const PlanField *fields, size_t n,
                     HlError *err);
/* The first field of rec that no listed name reads (itself or as a prefix of a dotted path), NULL
 * if none; its place through *loc (may be NULL). */
const char *plan_fields_unknown(const HlPVal *rec, const PlanField *fields, size_t n, const HlLoc **loc);
/* The plan module's name of a dimension: "a time (e.g. 60 s)", "a force (e.g. 500 N)", else
 * "a quantity in m^2 s^-1". */
const char *plan_dim_name(HlDim d, char *buf, size_t n);

/* ---- run settings checked twice (plan_settings.c) ----
 * `check` (the plan builder) and the tracking executor apply these same rules, so a study that
 * checks cleanly does not fail on them at run time. Each returns 0 or HL_ERR_INPUT with an
 * unlocated message naming the block; the caller places it at the field. */
/* The least mesh: the results are sampled at the start of each of the N intervals and the
 * analyses (peaks, impulses, series.sto) need two samples. */
#define PLAN_MESH_MIN 2
int plan_check_mesh(const char *problem, int mesh, HlError *err);
typedef enum { PLAN_WINDOW_TRIAL, PLAN_WINDOW_CYCLE, PLAN_WINDOW_SPAN } PlanWindowKind;
typedef struct {
  PlanWindowKind kind; /* TRIAL: no `window` (the trial's own); CYCLE: "cycle"; SPAN: [t0, t1] */
  double t0, t1;       /* SPAN, s */
} PlanWindow;
/* A condition's `window` field (win may be NULL): "cycle" or [start, end] in s with start < end. */
int plan_read_window(const char *condition, const HlPVal *win, PlanWindow *out, HlError *err);
/* A condition's `surrogate.samples` (ns may be NULL: *out = 0, the default): 10 to 1e6 poses. */
#define PLAN_SAMPLES_MIN 10
#define PLAN_SAMPLES_MAX 1000000
int plan_read_samples(const char *condition, const HlPVal *ns, int *out, HlError *err);
/* A condition's `check.mesh` (v may be NULL: *out = dflt): true re-solves each converged job on
 * twice its mesh, warm-started, and reports how its outputs change (docs/RESULTS.md). */
int plan_read_check_mesh(const char *condition, const HlPVal *v, int dflt, int *out, HlError *err);
/* A condition's `check.sensitivity` (v may be NULL: off): `false`, `true` (every assumption at
 * its default change, PLAN_SENS_LIST) or a record naming the assumptions to try with their
 * relative change (`tendon_stiffness = 20 %`; a fraction in (0, 0.9]). Each converged job is
 * re-solved, warm-started, with each model parameter moved by -x and +x; the threshold needs no
 * re-solve (docs/RESULTS.md "Sensitivity to the assumptions"). *field names the bad field
 * ("check.sensitivity" or "check.sensitivity.NAME") on error. */
#define PLAN_SENS_LIST(X)                                                                        \
  X(PLAN_SENS_F_MAX, "max_isometric_force", 0.10, "every muscle's maximal isometric force")     \
  X(PLAN_SENS_K_TENDON, "tendon_stiffness", 0.20, "every muscle's tendon stiffness k_T")         \
  X(PLAN_SENS_K_CONTACT, "contact_stiffness", 0.50, "the contact spheres' stiffness K")          \
  X(PLAN_SENS_THRESHOLD, "threshold", 0.10, "the adaptation threshold F0 (no re-solve)")
#define PLAN_SENS_ENUM(id, name, dflt, what) id,
typedef enum { PLAN_SENS_LIST(PLAN_SENS_ENUM) PLAN_SENS_N } PlanSensParam;
#undef PLAN_SENS_ENUM
#define PLAN_SENS_MAX_CHANGE 0.9
typedef struct {
  int on;
  double change[PLAN_SENS_N]; /* relative change tried as -x and +x; 0: not tried */
} PlanSensitivity;
const char *plan_sens_name(int param); /* "max_isometric_force" ...; NULL out of range */
int plan_read_check_sensitivity(const char *condition, const HlPVal *v, PlanSensitivity *out, const char **field,
                                HlError *err);

/* A condition's lab-file fields, for its trials' force files (docs/LANGUAGE.md "condition"):
 * `event_column` (a column name, or a list of them whose sum gives the events), `foot_forces`
 * (a record {right = ..., left = ...}, each a force identifier or a list of them: the columns
 * ID + x/y/z, as an ExternalLoads file names them; several are summed for the foot's events)
 * and `lab_rotation` (a C3D file's lab -> OpenSim axis rotation, "x-90"; data_c3d_rotation).
 * 0, or HL_ERR_INPUT with *field the dotted path of the field at fault ("foot_forces.right"). */
typedef struct {
  const HlPVal *event_column;   /* a string or a list of strings; NULL when absent */
  const HlPVal *foot_forces[2]; /* right, left: a string or a list of strings; NULL when absent */
  const char *lab_rotation;     /* NULL when absent */
} PlanLabFields;
int plan_read_lab_fields(const char *condition, const HlPVal *fields, PlanLabFields *out, const char **field,
                         HlError *err);

/* Render the plan as JSON (stable key order, strings escaped) or as readable text. The result
 * is NUL-terminated, allocated with hl_malloc (free with hl_free); NULL when out of memory. */
char *plan_json(const HlPlan *p, size_t *len);
char *plan_text(const HlPlan *p, size_t *len);
/* Render one expression in study-language syntax (hl_malloc'd). */
char *plan_expr_text(const HlExpr *e, size_t *len);

#endif
