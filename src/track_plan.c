/* track_plan.c: a study's problem block and condition mapped onto a TrackSpec (issue 9).
 *
 * The interpreter has type- and unit-checked what it knows (mesh, degree, scheme, guesses, cost,
 * constraints, solver.tol, solver.max_iter); every other field of the block is checked here
 * against one table: its kind (number, [lower, upper] pair, string), its dimension, and what it
 * does. Numbers, booleans and strings are read by the plan's field reader (plan_read_fields) and
 * dimensions are named by plan_dim_name. A field either maps onto a TrackSpec member, or names a
 * constant this version of the builder fixes (then any other value is an error: the study asked
 * for something the solve would not do). An unknown field, a wrong kind or unit is an HlError at
 * the study file, line and column.
 * The cost terms and constraints themselves are compiled by track_expr.c when the problem is
 * built (s->problem). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/track.h"

/* ---- the fields ---------------------------------------------------------------------------------- */
typedef enum { U_PLAIN, U_TIME, U_RATE, U_PLAIN_OR_RATE, U_ACCEL, U_TORQUE, U_STRESS, U_LENGTH, U_AREA, U_SPEED,
               U_S_PER_M, U_PER_M } Unit;
/* Each unit's dimension (exponents of m, kg, s; U_PLAIN_OR_RATE also takes a rate) and, where
 * this module's messages word it otherwise, its text; else plan_dim_name names it. ORDER: Unit */
static const struct {
  signed char m, kg, s;
  const char *what;
} units[] = {{0, 0, 0, NULL},  {0, 0, 1, "a time (e.g. 15 ms)"}, {0, 0, -1, NULL}, {0, 0, 0, "a plain number (or a rate)"},
             {1, 0, -2, NULL}, {2, 1, -2, NULL},  {-1, 1, -2, NULL}, {1, 0, 0, NULL},
             {2, 0, 0, NULL},  {1, 0, -1, NULL},  {-1, 0, 1, NULL},  {-1, 0, 0, NULL}};

static HlDim unit_dim(Unit u) {
  HlDim d = {{0}};
  d.e[HL_DIM_M] = units[u].m, d.e[HL_DIM_KG] = units[u].kg, d.e[HL_DIM_S] = units[u].s;
  return d;
}

static const char *unit_text(Unit u, char *buf, size_t n) {
  return units[u].what ? units[u].what : plan_dim_name(unit_dim(u), buf, n);
}

typedef enum { K_NUM, K_PAIR, K_STR, K_BOOL, K_LIST, K_ANY } Kind;

typedef enum {
  A_NONE,     /* read elsewhere (typed plan fields) or by a part not built yet */
  A_FIXED,    /* must equal fixed[] (this version does not vary it) */
  A_GRAVITY, A_K_TENDON, A_V_MAX, A_TAU_ACT, A_T_MAX, A_W_ACT, A_RESERVE, A_PRINT, A_WALL, A_HESSIAN, A_HISTORY,
  A_KNOT,     /* fn_smooth: the model's spline knots smoothed in the dynamics, >= 0 */
  A_CONTACT,  /* a double of the spec (offset), positive */
  A_CONTACT_PAIR, /* two doubles of the spec (offset), 0 < lower < upper */
  A_RADIUS, A_SPHERES,
  A_PERIODIC,      /* periodic = true | false */
  A_PERIODIC_FREE  /* periodic_free = ["coordinate", ...]: values left free by periodicity */
} Act;

typedef struct {
  const char *path; /* "muscle.activation_time"; "a.*" would match every field under a */
  Kind kind;
  Unit unit;
  Act act;
  double fixed[2];  /* A_FIXED numbers: the value, or the pair */
  const char *strs; /* K_STR: the accepted values, '|'-separated */
  const char *why;  /* A_FIXED: where the builder fixes it */
  size_t off;       /* A_CONTACT, A_CONTACT_PAIR: offsetof(TrackSpec, ...) */
} Field;
#define OFF(f) offsetof(TrackSpec, f)

static const Field fields[] = {
    {"mesh", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"degree", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"scheme", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"guesses", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"cost", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"constraints", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"gravity", K_NUM, U_ACCEL, A_GRAVITY, {0}, NULL, NULL, 0},
    {"keep", K_STR, U_PLAIN, A_FIXED, {0}, "lowest_cost", "track_solve keeps the converged guess of lower cost", 0},
    {"muscle.activation_time", K_NUM, U_TIME, A_FIXED, {MUSCLE_TAU_ACT}, NULL, "muscle.h MUSCLE_TAU_ACT", 0},
    {"muscle.deactivation_time", K_NUM, U_TIME, A_FIXED, {MUSCLE_TAU_DEACT}, NULL, "muscle.h MUSCLE_TAU_DEACT", 0},
    {"muscle.tendon_stiffness", K_NUM, U_PLAIN, A_K_TENDON, {0}, NULL, NULL, 0},
    {"muscle.max_contraction_velocity", K_NUM, U_PLAIN_OR_RATE, A_V_MAX, {0}, NULL, NULL, 0},
    {"muscle.fibre_damping", K_NUM, U_PLAIN, A_FIXED, {MUSCLE_DAMPING}, NULL, "muscle.h MUSCLE_DAMPING", 0},
    {"muscle.specific_tension", K_NUM, U_STRESS, A_FIXED, {MUSCLE_SPECIFIC_TENSION * 1e4}, NULL,
     "the model's own F_M0 are used, not rescaled from volume", 0},
    {"torque_actuator.delay", K_NUM, U_TIME, A_TAU_ACT, {0}, NULL, NULL, 0},
    {"torque_actuator.max_torque", K_NUM, U_TORQUE, A_T_MAX, {0}, NULL, NULL, 0},
    {"torque_actuator.activation_weight", K_NUM, U_PLAIN, A_W_ACT, {0}, NULL, NULL, 0},
    {"bounds.kinematics_margin", K_NUM, U_PLAIN, A_FIXED, {1}, NULL, "track.c, docs/FORMULATION.md 6.5", 0},
    {"bounds.activation", K_PAIR, U_PLAIN, A_FIXED, {0, 1}, NULL, "track.c, docs/FORMULATION.md 6.5", 0},
    {"bounds.tendon_force", K_PAIR, U_PLAIN, A_FIXED, {0, 5}, NULL, "track.c, docs/FORMULATION.md 6.5", 0},
    {"bounds.activation_rate", K_PAIR, U_RATE, A_FIXED, {-1 / MUSCLE_TAU_DEACT, 1 / MUSCLE_TAU_ACT}, NULL,
     "muscle_activation_rate_bounds", 0},
    {"bounds.tendon_force_rate", K_PAIR, U_RATE, A_FIXED, {-100, 100}, NULL, "track.c, docs/FORMULATION.md 6.5", 0},
    {"bounds.torque_activation", K_PAIR, U_PLAIN, A_FIXED, {-1, 1}, NULL, "track.c, docs/FORMULATION.md 6.5", 0},
    {"bounds.reserve", K_PAIR, U_TORQUE, A_RESERVE, {0}, NULL, NULL, 0},
    {"bounds.contact_stiffness", K_PAIR, U_STRESS, A_CONTACT_PAIR, {0}, NULL, NULL, OFF(contact.k_bounds)},
    {"bounds.contact_dissipation", K_PAIR, U_S_PER_M, A_CONTACT_PAIR, {0}, NULL, NULL, OFF(contact.c_bounds)},
    {"bounds.sphere_offset", K_NUM, U_LENGTH, A_CONTACT, {0}, NULL, NULL, OFF(contact.centre_bound)},
    {"contact.stiffness", K_NUM, U_STRESS, A_CONTACT, {0}, NULL, NULL, OFF(contact.k)},
    {"contact.dissipation", K_NUM, U_S_PER_M, A_CONTACT, {0}, NULL, NULL, OFF(contact.c)},
    {"contact.radius", K_NUM, U_LENGTH, A_RADIUS, {0}, NULL, NULL, 0},
    {"contact.static_friction", K_NUM, U_PLAIN, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.mu_static)},
    {"contact.dynamic_friction", K_NUM, U_PLAIN, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.mu_dynamic)},
    {"contact.viscous_friction", K_NUM, U_S_PER_M, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.mu_viscous)},
    {"contact.transition_velocity", K_NUM, U_SPEED, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.v_trans)},
    {"contact.smoothing", K_NUM, U_AREA, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.eps)},
    {"contact.velocity_switch", K_NUM, U_S_PER_M, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.b_rate)},
    {"contact.depth_switch", K_NUM, U_PER_M, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.b_depth)},
    {"contact.switch_floor", K_NUM, U_PLAIN, A_CONTACT, {0}, NULL, NULL, OFF(contact.consts.eps2)},
    {"contact.spheres", K_ANY, U_PLAIN, A_SPHERES, {0}, NULL, NULL, 0},
    {"solver.name", K_STR, U_PLAIN, A_FIXED, {0}, "ipopt", "track_solve", 0},
    {"solver.linear_solver", K_STR, U_PLAIN, A_FIXED, {0}, "mumps", "the IPOPT build", 0},
    {"solver.hessian", K_STR, U_PLAIN, A_HESSIAN, {0}, "exact|limited-memory", "the IPOPT Hessian options", 0},
    {"solver.limited_memory_max_history", K_NUM, U_PLAIN, A_HISTORY, {0}, NULL, NULL, 0},
    {"solver.mu_strategy", K_STR, U_PLAIN, A_FIXED, {0}, "adaptive", "track_solve", 0},
    {"solver.tol", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"solver.max_iter", K_ANY, U_PLAIN, A_NONE, {0}, NULL, NULL, 0},
    {"solver.print_level", K_NUM, U_PLAIN, A_PRINT, {0}, NULL, NULL, 0},
    {"solver.max_wall_time", K_NUM, U_TIME, A_WALL, {0}, NULL, NULL, 0},
    {"model.knot_smoothing", K_NUM, U_PLAIN, A_KNOT, {0}, NULL, NULL, 0},
    {"periodic", K_BOOL, U_PLAIN, A_PERIODIC, {0}, NULL, NULL, 0},
    {"periodic_free", K_LIST, U_PLAIN, A_PERIODIC_FREE, {0}, NULL, NULL, 0},
};
#define NFIELDS (sizeof fields / sizeof fields[0])
static const char *const records[] = {"muscle", "torque_actuator", "bounds", "contact", "solver", "model"};

typedef struct {
  TrackSpec *s;
  const HlPlan *p;
  const HlProblem *P;
  HlError *err;
  const HlLoc *free_loc; /* where periodic_free was given (NULL: not given) */
} Ctx;

/* An error at loc (the problem block's place when NULL): "problem 'name': " + message. */
static int fail(Ctx *c, const HlLoc *loc, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int fail(Ctx *c, const HlLoc *loc, const char *fmt, ...) {
  HlLoc at = loc ? *loc : c->P->loc;
  if (!at.file || !*at.file) at.file = c->p->file;
  va_list ap;
  va_start(ap, fmt);
  hl_verror(c->err, HL_ERR_INPUT, fmt, ap);
  va_end(ap);
  hl_error_prefix(c->err, "problem '%s': ", c->P->name ? c->P->name : "?");
  hl_error_locate(c->err, at);
  return HL_ERR_INPUT;
}

static int unit_is(const HlDim *d, Unit u) {
  if (u == U_PLAIN_OR_RATE) return unit_is(d, U_PLAIN) || unit_is(d, U_RATE);
  HlDim w = unit_dim(u);
  return memcmp(d->e, w.e, sizeof w.e) == 0;
}

static const char *kind_text(const HlPVal *v) {
  static const char *const k[] = {"a number", "a boolean", "a string", "a list", "a record", "a symbolic expression", "a function"};
  return v->kind <= HL_PV_FUNC ? k[v->kind] : "a value";
}

/* Field `path` of the problem block through the plan's field reader (kind, dimension dim, the
 * value into out); the message "problem 'name': 'path' must be <what>, found ..." at the field. */
static int read_field(Ctx *c, const char *path, PlanFieldKind kind, HlDim dim, const char *what, void *out) {
  char block[300];
  snprintf(block, sizeof block, "problem '%s'", c->P->name ? c->P->name : "?");
  const PlanField f = {.name = path, .kind = kind, .dim = dim, .what = what, .out = out};
  HlLoc at = c->P->loc;
  if (!at.file || !*at.file) at.file = c->p->file;
  int st = plan_read_fields(c->P->fields, at, block, &f, 1, c->err);
  if (st && c->err && !c->err->file[0]) hl_error_locate(c->err, at);
  return st;
}

/* A number of unit u: the field `path` itself (field = 1: read by the plan's reader) or an item of
 * it (a pair's bound, a sphere's coordinate). A number of another dimension names the unit it
 * was written in. */
static int num_of(Ctx *c, const HlPVal *v, const HlLoc *loc, const char *path, Unit u, int field, double *out) {
  char w[96];
  if (v->kind == HL_PV_NUM && !unit_is(&v->dim, u))
    return fail(c, loc, "'%s' must be %s, but its unit is %s", path, unit_text(u, w, sizeof w),
                v->unit && *v->unit ? v->unit : "of another dimension");
  if (field) {
    if (read_field(c, path, PLAN_FIELD_NUM, v->kind == HL_PV_NUM ? v->dim : unit_dim(u), unit_text(u, w, sizeof w), out))
      return HL_ERR_INPUT;
  } else {
    if (v->kind != HL_PV_NUM) return fail(c, loc, "'%s' must be %s, found %s", path, unit_text(u, w, sizeof w), kind_text(v));
    *out = v->num;
  }
  if (!isfinite(*out)) return fail(c, loc, "'%s' must be finite", path);
  return 0;
}

static int same(double a, double b) { return fabs(a - b) <= 1e-9 * fmax(1, fmax(fabs(a), fabs(b))); }

static int str_in(const char *s, const char *list) {
  size_t n = strlen(s);
  for (const char *p = list; p && *p;) {
    const char *e = strchr(p, '|');
    size_t k = e ? (size_t)(e - p) : strlen(p);
    if (k == n && strncmp(p, s, n) == 0) return 1;
    p = e ? e + 1 : NULL;
  }
  return 0;
}

static int spheres(Ctx *c, const HlPVal *v, const HlLoc *loc);

/* periodic_free = ["pelvis_tx", ...]: coordinates of the model whose values periodicity leaves
 * free (their speeds stay periodic); checked against `periodic` once every field is read */
static int periodic_free(Ctx *c, const HlPVal *v, const HlLoc *loc, const char *path) {
  TrackSpec *s = c->s;
  if (v->kind != HL_PV_LIST) return fail(c, loc, "'%s' must be a list of coordinate names, found %s", path, kind_text(v));
  for (size_t i = 0; i < v->n; i++) {
    const HlPVal *x = &v->items[i];
    if (x->kind != HL_PV_STR) return fail(c, loc, "%s[%zu] must be a coordinate name (a string), found %s", path, i, kind_text(x));
    int k = s->model ? osim_find_coord(s->model, x->str) : -1;
    if (k < 0)
      return fail(c, loc, "%s[%zu]: no coordinate '%s' in the model %s", path, i, x->str,
                  s->model && s->model->file ? s->model->file : "");
    if (s->periodicity.free) s->periodicity.free[k] = 1;
  }
  c->free_loc = loc;
  return 0;
}

/* One field: check its kind and unit, then apply it. */
static int apply(Ctx *c, const Field *f, const HlPVal *v, const HlLoc *loc, const char *path) {
  TrackSpec *s = c->s;
  double x[2] = {0, 0};
  if (f->act == A_SPHERES) return spheres(c, v, loc);
  if (f->kind == K_ANY) return 0;
  if (f->kind == K_BOOL) return read_field(c, path, PLAN_FIELD_BOOL, (HlDim){{0}}, NULL, &s->periodicity.on);
  if (f->kind == K_LIST) return periodic_free(c, v, loc, path);
  if (f->kind == K_STR) {
    const char *str;
    if (read_field(c, path, PLAN_FIELD_STR, (HlDim){{0}}, NULL, &str)) return HL_ERR_INPUT;
    if (!str_in(str, f->strs)) return fail(c, loc, "%s = \"%s\" is not supported (expected %s; %s)", path, str, f->strs, f->why);
    if (f->act == A_HESSIAN) s->solver.lbfgs = strcmp(str, "limited-memory") == 0;
    return 0;
  }
  if (f->kind == K_PAIR) {
    if (v->kind != HL_PV_LIST || v->n != 2) return fail(c, loc, "'%s' must be a pair [lower, upper], found %s", path, kind_text(v));
    for (int i = 0; i < 2; i++)
      if (num_of(c, &v->items[i], loc, path, f->unit, 0, &x[i])) return HL_ERR_INPUT;
    if (!(x[0] < x[1])) return fail(c, loc, "'%s': the lower bound %g must be below the upper bound %g", path, x[0], x[1]);
  } else if (num_of(c, v, loc, path, f->unit, 1, &x[0])) {
    return HL_ERR_INPUT;
  }
  switch (f->act) {
  case A_FIXED:
    if (!same(x[0], f->fixed[0]) || (f->kind == K_PAIR && !same(x[1], f->fixed[1]))) {
      if (f->kind == K_PAIR)
        return fail(c, loc, "%s = [%g, %g] (SI) is not supported: this version fixes it at [%g, %g] (%s)", path, x[0], x[1], f->fixed[0], f->fixed[1], f->why);
      return fail(c, loc, "%s = %g (SI) is not supported: this version fixes it at %g (%s)", path, x[0], f->fixed[0], f->why);
    }
    return 0;
  case A_GRAVITY:
    if (!(x[0] >= 0)) return fail(c, loc, "'gravity' cannot be negative"); /* 0: microgravity, solved as written */
    s->gravity = x[0];
    return 0;
  case A_K_TENDON:
  case A_V_MAX:
    if (!(x[0] > 0)) return fail(c, loc, "'%s' must be positive", path);
    if (f->act == A_K_TENDON) s->muscles.k_tendon = x[0];
    else s->muscles.v_max_rel = x[0];
    for (int j = 0; j < s->muscles.n; j++) { /* muscles already added */
      if (f->act == A_K_TENDON) s->muscles.mp[j].k_tendon = x[0];
      else s->muscles.mp[j].v_max = x[0] * s->muscles.mp[j].l_opt;
    }
    return 0;
  case A_TAU_ACT:
    if (!(x[0] > 0)) return fail(c, loc, "'%s' must be positive", path);
    s->tau_act = x[0];
    return 0;
  case A_T_MAX:
    if (!(x[0] > 0)) return fail(c, loc, "'%s' must be positive", path);
    for (int k = 0; s->model && k < s->model->ncoords; k++) s->tmax[k] = x[0];
    return 0;
  case A_W_ACT:
    if (x[0] < 0) return fail(c, loc, "'%s' cannot be negative", path);
    s->w_act = x[0];
    return 0;
  case A_RESERVE:
    if (!same(-x[0], x[1]) || !(x[1] > 0))
      return fail(c, loc, "'%s' must be symmetric, [-r, r] with r > 0, found [%g, %g] N*m", path, x[0], x[1]);
    s->res_bound = x[1];
    return 0;
  case A_PRINT:
    if (x[0] != floor(x[0]) || x[0] < 0 || x[0] > 12) return fail(c, loc, "'%s' must be a whole number in 0..12", path);
    s->solver.print_level = (int)x[0];
    return 0;
  case A_HISTORY:
    if (x[0] != floor(x[0]) || x[0] < 1 || x[0] > 100) return fail(c, loc, "'%s' must be a whole number in 1..100", path);
    s->solver.lbfgs_history = (int)x[0];
    return 0;
  case A_WALL:
    if (!(x[0] > 0)) return fail(c, loc, "'%s' must be positive", path);
    s->solver.max_wall_s = x[0];
    return 0;
  case A_KNOT:
    if (!(x[0] >= 0)) return fail(c, loc, "'%s' must be 0 (OpenSim's splines exactly) or a positive width", path);
    s->fn_smooth = x[0];
    return 0;
  case A_CONTACT:
  case A_CONTACT_PAIR: {
    double *d = (double *)((char *)s + f->off);
    int floor_ok = strcmp(path, "contact.switch_floor") == 0; /* the tanh floor may be 0 */
    if (floor_ok ? x[0] < 0 : !(x[0] > 0)) return fail(c, loc, "'%s' must be %s", path, floor_ok ? "0 or more" : "positive");
    d[0] = x[0];
    if (f->act == A_CONTACT_PAIR) d[1] = x[1];
    return 0;
  }
  case A_RADIUS:
    if (!(x[0] > 0)) return fail(c, loc, "'%s' must be positive", path);
    for (int i = 0; i < s->contact.nspheres; i++) s->contact.sphere[i].radius = x[0];
    return 0;
  default:
    return 0;
  }
}

/* contact.spheres: the right foot's initial centres as {body = "calcn" | "toes", x, y, z}. This
 * version builds the paper's layout (track_spec_foot_layout, contact_foot_layout): the list must
 * be that layout. */
static int spheres(Ctx *c, const HlPVal *v, const HlLoc *loc) {
  ContactSite site[CONTACT_SPHERES_PER_FOOT];
  int n = contact_foot_layout('r', site);
  if (v->kind != HL_PV_LIST) return fail(c, loc, "'contact.spheres' must be a list of {body, x, y, z} records, found %s", kind_text(v));
  if ((int)v->n != n) return fail(c, loc, "contact.spheres: %zu spheres given; this version builds the paper's %d per foot", v->n, n);
  for (int i = 0; i < n; i++) {
    const HlPVal *r = &v->items[i], *b = plan_field(r, "body");
    if (r->kind != HL_PV_REC || !b || b->kind != HL_PV_STR)
      return fail(c, loc, "contact.spheres[%d] must be a record {body = \"calcn\", x = ..., y = ..., z = ...}", i);
    size_t bl = strlen(b->str);
    if (strncmp(site[i].body, b->str, bl) != 0 || strcmp(site[i].body + bl, "_r") != 0)
      return fail(c, loc, "contact.spheres[%d]: body '%s' is not supported: this version builds the paper's layout (%s)", i, b->str, site[i].body);
    for (int a = 0; a < 3; a++) {
      const char key[2] = {(char)('x' + a), 0};
      const HlPVal *x = plan_field(r, key);
      double val;
      if (!x) return fail(c, loc, "contact.spheres[%d] lacks '%s'", i, key);
      if (num_of(c, x, loc, "contact.spheres[].x/y/z", U_LENGTH, 0, &val)) return HL_ERR_INPUT;
      if (!same(val, site[i].centre[a]))
        return fail(c, loc, "contact.spheres[%d].%s = %g m is not supported: this version builds the paper's layout (%g m; track_spec_foot_layout)",
                    i, key, val, site[i].centre[a]);
    }
  }
  return 0;
}

static const Field *field_of(const char *path) {
  for (size_t i = 0; i < NFIELDS; i++) {
    const char *f = fields[i].path;
    size_t n = strlen(f);
    if (n > 2 && strcmp(f + n - 2, ".*") == 0 ? strncmp(path, f, n - 1) == 0 : strcmp(path, f) == 0) return &fields[i];
  }
  return NULL;
}

static const char known_text[] =
    "mesh, degree, scheme, guesses, cost, constraints, gravity, keep, muscle.{activation_time, deactivation_time, "
    "tendon_stiffness, max_contraction_velocity, fibre_damping, specific_tension}, torque_actuator.{delay, max_torque, "
    "activation_weight}, bounds.{kinematics_margin, activation, tendon_force, activation_rate, tendon_force_rate, "
    "torque_activation, reserve, contact_stiffness, contact_dissipation, sphere_offset}, contact.{stiffness, "
    "dissipation, radius, static_friction, dynamic_friction, viscous_friction, transition_velocity, smoothing, "
    "velocity_switch, depth_switch, switch_floor, spheres}, solver.{name, "
    "linear_solver, hessian, limited_memory_max_history, mu_strategy, tol, max_iter, print_level, max_wall_time}, "
    "model.knot_smoothing, periodic, periodic_free";

/* Every field of record rec (under prefix, "" at the top). */
static int walk(Ctx *c, const HlPVal *rec, const char *prefix) {
  for (size_t i = 0; i < rec->n; i++) {
    char path[256];
    snprintf(path, sizeof path, "%s%s%s", prefix, *prefix ? "." : "", rec->keys[i]);
    const HlPVal *v = &rec->items[i];
    const HlLoc *loc = rec->locs ? &rec->locs[i] : NULL;
    int is_rec = 0;
    for (size_t k = 0; !*prefix && k < sizeof records / sizeof records[0]; k++) is_rec |= strcmp(path, records[k]) == 0;
    if (is_rec) {
      if (v->kind != HL_PV_REC) return fail(c, loc, "'%s' must be a record of fields (%s.NAME = ...), found %s", path, path, kind_text(v));
      if (walk(c, v, path)) return HL_ERR_INPUT;
      continue;
    }
    const Field *f = field_of(path);
    if (!f) return fail(c, loc, "unknown field '%s' (the tracking problem reads %s)", path, known_text);
    if (apply(c, f, v, loc, path)) return HL_ERR_INPUT;
  }
  return 0;
}

int track_spec_from_plan(TrackSpec *s, const HlPlan *p, int problem, int cond, HlError *err) {
  if (!p || problem < 0 || (size_t)problem >= p->nproblems) {
    return hl_error(err, HL_ERR_INPUT, "track: plan has no problem %d", problem);
  }
  const HlProblem *P = &p->problems[problem];
  Ctx c = {s, p, P, err, NULL};
  if (P->mesh > 0 && plan_check_mesh(P->name, P->mesh, err)) { /* the rule `check` applies too */
    const HlLoc *at = plan_field_loc(P->fields, "mesh");
    HlLoc l = at ? *at : P->loc;
    if (!l.file || !l.file[0]) l.file = p->file;
    hl_error_locate(err, l);
    return HL_ERR_INPUT;
  }
  if (P->mesh > 0) s->solver.N = P->mesh;
  if (P->degree > 0) s->solver.degree = P->degree;
  if (P->scheme && strcmp(P->scheme, "radau") != 0) return fail(&c, &P->loc, "scheme '%s' is not supported (radau only)", P->scheme);
  if (!isnan(P->tol) && P->tol > 0) s->solver.tol = P->tol;
  if (P->max_iter > 0) s->solver.max_iter = P->max_iter;
  if (P->nguesses) {
    s->solver.guesses = 0;
    for (size_t i = 0; i < P->nguesses; i++) {
      if (strcmp(P->guesses[i], "data_informed") == 0) s->solver.guesses |= TRACK_GUESS_DATA;
      else if (strcmp(P->guesses[i], "zero") == 0) s->solver.guesses |= TRACK_GUESS_ZERO;
      else return fail(&c, &P->loc, "unknown guess '%s'", P->guesses[i]);
    }
  }
  if (P->fields && P->fields->kind == HL_PV_REC && walk(&c, P->fields, "")) return HL_ERR_INPUT;
  if (c.free_loc && !s->periodicity.on)
    return fail(&c, c.free_loc, "'periodic_free' needs 'periodic = true' (it names the coordinates periodicity leaves free)");
  s->problem = P->ncosts || P->nconstraints ? P : NULL;
  if (cond >= 0 && (size_t)cond < p->nconditions) {
    const HlCondition *C = &p->conditions[cond];
    if (!isnan(C->gravity)) s->gravity = C->gravity; /* as written: 0 g0 is solved at g = 0 */
    if (C->support.kind == HL_SUPPORT_VERTICAL_FORCE && C->support.body && s->model && s->support_body >= 0) {
      int b = osim_find_body(s->model, C->support.body);
      if (b < 0) {
        HlLoc at = C->loc;
        if (!at.file) at.file = p->file;
        return hl_error_at(err, HL_ERR_REF, at, "condition '%s': the support acts on body '%s', absent from the model %s",
                           C->name, C->support.body, s->model->file ? s->model->file : "");
      }
      s->support_body = b;
    }
  }
  return 0;
}
