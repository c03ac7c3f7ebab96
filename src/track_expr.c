/* track_expr.c: a problem's cost terms and constraints (plan.h HlExpr) compiled to sx scalars at
 * one point of the transcription (track_expr.h).
 *
 * Two walks over the tree. The point walk (pt) turns an expression without integral(...) into
 * one Sx and its actual dimension: the language checked units assuming a coordinate read
 * through a set variable is a rotation, so a sum over `coordinates` that also meets a
 * translation is caught here, member by member. The term walk (term) accepts what the
 * transcription can integrate: constants times integral(...), and sums and differences of such.
 *
 * Availability. A quantity the builder does not have (an invalid Sx: no reference column, no
 * GRF load on that side, a reserve index beyond the problem's) is TE_NA. Inside a sum it only
 * removes that summand: a set sum drops a member when the quantity was read through the sum's
 * own variable, an unrolled list sum (HL_EX_ADDN) drops any summand that reads one. That is how
 * "sum over the tracked coordinates" and the protocol's six GRF components on a one-foot trial
 * read. Anywhere else TE_NA is an error. Unknown names are always errors.
 *
 * The tree height is bounded by the language (plan.h), so the walks recurse. */
#include "hypoload/track_expr.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"

enum { TE_OK = 0, TE_ERR = -1, TE_NA = -2 };

/* A set variable bound by an enclosing sum: the member (index into the builder's array). */
typedef struct Bind {
  int var;
  HlSetKind set;
  int member;
  const struct Bind *up;
} Bind;

typedef struct {
  const TrackExprVars *v;
  const char *what; /* "cost.effort", "constraints.knee" or NULL */
  HlError *err;     /* NULL: the caller only wants the code */
  int na_var;       /* after TE_NA: the set variable the missing quantity was read through, 0 none */
} Cx;

/* An error at expression e ("cost.effort: " + message, at e's place); returns rc (TE_ERR or
 * TE_NA: how the walk goes on), the error's own code is HL_ERR_INPUT. */
static int fail(Cx *c, int rc, const HlExpr *e, const char *fmt, ...) {
  if (!c->err) return rc;
  va_list ap;
  va_start(ap, fmt);
  hl_verror(c->err, HL_ERR_INPUT, fmt, ap);
  va_end(ap);
  if (c->what) hl_error_prefix(c->err, "%s: ", c->what);
  if (e) hl_error_locate(c->err, e->loc);
  return rc;
}

/* ---- dimensions ---------------------------------------------------------------------------- */
static HlDim dim3(int m, int kg, int s) {
  HlDim d = {{0}};
  d.e[HL_DIM_M] = (int8_t)m, d.e[HL_DIM_KG] = (int8_t)kg, d.e[HL_DIM_S] = (int8_t)s;
  return d;
}
static int dim_eq(HlDim a, HlDim b) { return memcmp(a.e, b.e, sizeof a.e) == 0; }
static int dim_plain(HlDim a) { return dim_eq(a, dim3(0, 0, 0)); }
/* a * b^k; 0 when an exponent leaves int8 range */
static int dim_comb(HlDim a, HlDim b, int k, HlDim *out) {
  for (int i = 0; i < HL_NDIM; i++) {
    long x = a.e[i] + (long)k * b.e[i];
    if (x < -100 || x > 100) return 0;
    out->e[i] = (int8_t)x;
  }
  return 1;
}

/* "kg*m^2*s^-2", "m", "plain" */
static const char *dim_text(HlDim d, char *buf, size_t n) {
  static const char *base[HL_NDIM] = {"m", "kg", "s", "A", "K", "mol", "cd"};
  size_t k = 0;
  buf[0] = 0;
  for (int i = 0; i < HL_NDIM && k < n; i++) {
    if (!d.e[i]) continue;
    int w = d.e[i] == 1 ? snprintf(buf + k, n - k, "%s%s", k ? "*" : "", base[i])
                        : snprintf(buf + k, n - k, "%s%s^%d", k ? "*" : "", base[i], d.e[i]);
    if (w < 0) break;
    k += (size_t)w;
  }
  if (!buf[0]) snprintf(buf, n, "plain");
  return buf;
}

/* An error whose message names two dimensions: fmt has two %s for them. */
static int dim_fail(Cx *c, const HlExpr *e, const char *fmt, HlDim a, HlDim b) {
  char d1[64], d2[64];
  return fail(c, TE_ERR, e, fmt, dim_text(a, d1, sizeof d1), dim_text(b, d2, sizeof d2));
}

static int dim_fail1(Cx *c, const HlExpr *e, const char *fmt, HlDim a, double x) {
  char d1[64];
  return fail(c, TE_ERR, e, fmt, dim_text(a, d1, sizeof d1), x);
}

/* ---- sets and quantities ------------------------------------------------------------------- */
typedef enum { ARG_COORD, ARG_MUSCLE, ARG_GRF, ARG_RESERVE } ArgKind;

static ArgKind arg_kind(HlExprOp op) {
  switch (op) {
  case HL_EX_ACTIVATION: case HL_EX_ACTIVATION_DOT: case HL_EX_TENDON_FORCE: case HL_EX_TENDON_FORCE_NORM:
  case HL_EX_TENDON_FORCE_NORM_DOT: case HL_EX_VOLUME_FRACTION: return ARG_MUSCLE;
  case HL_EX_GRF: case HL_EX_GRF_REF: return ARG_GRF;
  case HL_EX_RESERVE: return ARG_RESERVE;
  default: return ARG_COORD;
  }
}
static int is_quantity(HlExprOp op) { return op >= HL_EX_Q && op <= HL_EX_VOLUME_FRACTION; }

static int flag(const int *a, int i) { return a ? a[i] : 0; }

/* Size of the builder's array a set runs over, and whether member i belongs to the set. */
static int set_span(const TrackExprVars *v, HlSetKind s) {
  switch (s) {
  case HL_SET_MUSCLES: return v->nmuscles;
  case HL_SET_GRF_COMPONENTS: return v->ngrf;
  case HL_SET_RESERVES: return v->nreserves;
  case HL_SET_COORDINATES: case HL_SET_ROTATIONS: case HL_SET_TRANSLATIONS: case HL_SET_NON_PELVIS: return v->ncoords;
  default: return 0;
  }
}
static int set_has(const TrackExprVars *v, HlSetKind s, int i) {
  switch (s) {
  case HL_SET_ROTATIONS: return !flag(v->coord_translational, i);
  case HL_SET_TRANSLATIONS: return flag(v->coord_translational, i);
  case HL_SET_NON_PELVIS: return !flag(v->coord_pelvis, i);
  default: return 1;
  }
}
static ArgKind set_kind(HlSetKind s) {
  return s == HL_SET_MUSCLES ? ARG_MUSCLE : s == HL_SET_GRF_COMPONENTS ? ARG_GRF : s == HL_SET_RESERVES ? ARG_RESERVE : ARG_COORD;
}

static int find_name(const char *const *names, int n, const char *s) {
  for (int i = 0; names && i < n; i++)
    if (names[i] && strcmp(names[i], s) == 0) return i;
  return -1;
}

/* "knee_angle_r", "grf(3)", "reserve(1) (knee_angle_r)" for messages */
static const char *member_text(const TrackExprVars *v, ArgKind k, int i, char *buf, size_t n) {
  const char *nm = k == ARG_COORD && v->coord_name ? v->coord_name[i] : k == ARG_MUSCLE && v->muscle_name ? v->muscle_name[i]
                 : k == ARG_RESERVE && v->reserve_name ? v->reserve_name[i] : NULL;
  if (nm) snprintf(buf, n, "'%s'", nm);
  else snprintf(buf, n, "%s %d", k == ARG_GRF ? "component" : "member", i);
  return buf;
}

/* The member a quantity reads: by its set variable, its name or its index. */
static int member(Cx *c, const HlExpr *e, const Bind *b, int *out) {
  const TrackExprVars *v = c->v;
  ArgKind k = arg_kind(e->op);
  const char *q = plan_expr_op_name(e->op);
  if (e->var > 0) {
    for (; b && b->var != e->var; b = b->up) {}
    if (!b) return fail(c, TE_ERR, e, "%s(%s): its set variable is not bound by an enclosing sum", q, e->var_name ? e->var_name : "?");
    if (set_kind(b->set) != k)
      return fail(c, TE_ERR, e, "%s(%s): '%s' runs over %s", q, e->var_name ? e->var_name : "?", e->var_name ? e->var_name : "?", plan_set_name(b->set));
    *out = b->member;
    return TE_OK;
  }
  if (e->name) {
    int i = k == ARG_COORD ? find_name(v->coord_name, v->ncoords, e->name)
          : k == ARG_MUSCLE ? find_name(v->muscle_name, v->nmuscles, e->name)
          : k == ARG_RESERVE ? find_name(v->reserve_name, v->nreserves, e->name) : -1;
    if (i < 0) {
      if (k == ARG_COORD) return fail(c, TE_ERR, e, "%s(\"%s\"): unknown coordinate '%s' (the model has %d coordinates)", q, e->name, e->name, v->ncoords);
      if (k == ARG_MUSCLE) return fail(c, TE_ERR, e, "%s(\"%s\"): unknown muscle '%s' (not among the problem's %d muscles)", q, e->name, e->name, v->nmuscles);
      return fail(c, TE_ERR, e, "%s(\"%s\"): no reserve actuator on a coordinate named '%s'", q, e->name, e->name);
    }
    *out = i;
    return TE_OK;
  }
  int n = k == ARG_COORD ? v->ncoords : k == ARG_MUSCLE ? v->nmuscles : k == ARG_GRF ? v->ngrf : v->nreserves;
  if (e->index < 0) return fail(c, TE_ERR, e, "%s: no argument", q);
  if (e->index >= n) {
    c->na_var = 0;
    if (k == ARG_GRF)
      return fail(c, TE_NA, e, "%s(%d): this problem has %d ground reaction components (expected 0..%d)", q, e->index, n, n - 1);
    if (k == ARG_RESERVE)
      return fail(c, TE_NA, e, "%s(%d): this problem has %d reserve actuators (expected 0..%d)", q, e->index, n, n - 1);
    return fail(c, TE_ERR, e, "%s(%d): index beyond the %d members", q, e->index, n);
  }
  *out = e->index;
  return TE_OK;
}

/* The Sx array of a quantity (NULL when the builder has none) */
static const Sx *quantity_array(const TrackExprVars *v, HlExprOp op) {
  switch (op) {
  case HL_EX_Q: return v->q;
  case HL_EX_QDOT: return v->qdot;
  case HL_EX_QDDOT: return v->qddot;
  case HL_EX_Q_REF: return v->q_ref;
  case HL_EX_QDOT_REF: return v->qdot_ref;
  case HL_EX_MOMENT: return v->moment;
  case HL_EX_MOMENT_REF: return v->moment_ref;
  case HL_EX_ACTIVATION: return v->activation;
  case HL_EX_ACTIVATION_DOT: return v->activation_dot;
  case HL_EX_TENDON_FORCE: return v->tendon_force;
  case HL_EX_TENDON_FORCE_NORM: return v->tendon_force_norm;
  case HL_EX_TENDON_FORCE_NORM_DOT: return v->tendon_force_norm_dot;
  case HL_EX_GRF: return v->grf;
  case HL_EX_GRF_REF: return v->grf_ref;
  case HL_EX_RESERVE: return v->reserve;
  default: return NULL;
  }
}

/* Dimension of quantity op at member i (translations in m and N where the quantity is one). */
static HlDim quantity_dim(const TrackExprVars *v, HlExprOp op, int i) {
  int tr = 0;
  if (arg_kind(op) == ARG_COORD) tr = flag(v->coord_translational, i);
  if (op == HL_EX_RESERVE && v->reserve_name) {
    int c = find_name(v->coord_name, v->ncoords, v->reserve_name[i]);
    tr = c >= 0 && flag(v->coord_translational, c);
  }
  switch (op) {
  case HL_EX_Q: case HL_EX_Q_REF: return dim3(tr, 0, 0);
  case HL_EX_QDOT: case HL_EX_QDOT_REF: return dim3(tr, 0, -1);
  case HL_EX_QDDOT: return dim3(tr, 0, -2);
  case HL_EX_MOMENT: case HL_EX_MOMENT_REF: case HL_EX_RESERVE: return dim3(tr ? 1 : 2, 1, -2);
  case HL_EX_ACTIVATION_DOT: case HL_EX_TENDON_FORCE_NORM_DOT: return dim3(0, 0, -1);
  case HL_EX_TENDON_FORCE: case HL_EX_GRF: case HL_EX_GRF_REF: return dim3(1, 1, -2);
  default: return dim3(0, 0, 0);
  }
}

static int quantity(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  const TrackExprVars *v = c->v;
  int i = 0, rc = member(c, e, b, &i);
  if (rc) return rc;
  const char *q = plan_expr_op_name(e->op);
  char mt[160];
  member_text(v, arg_kind(e->op), i, mt, sizeof mt);
  *dim = quantity_dim(v, e->op, i);
  if (e->op == HL_EX_VOLUME_FRACTION) {
    if (!v->volume_fraction) {
      c->na_var = e->var;
      return fail(c, TE_NA, e, "volume_fraction of %s is not available in this problem", mt);
    }
    *out = sx_num(v->g, v->volume_fraction[i]);
    return TE_OK;
  }
  const Sx *a = quantity_array(v, e->op);
  if (!a || !sx_valid(a[i])) {
    int ref = e->op == HL_EX_Q_REF || e->op == HL_EX_QDOT_REF || e->op == HL_EX_MOMENT_REF || e->op == HL_EX_GRF_REF;
    c->na_var = e->var;
    return fail(c, TE_NA, e, "%s of %s is not available: %s", q, mt,
                ref ? "the trial has no reference data for it" : "this problem has no such variable");
  }
  *out = a[i];
  return TE_OK;
}

/* ---- point expressions -------------------------------------------------------------------- */
static int pt(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim);

static int sum_dim_fail(Cx *c, const HlExpr *e, int i, HlDim di, int j, HlDim dj) {
  char d1[64], d2[64], m1[160], m2[160];
  ArgKind k = set_kind(e->set);
  return fail(c, TE_ERR, e, "the summand is %s for %s but %s for %s; sum %s separately", dim_text(di, d1, sizeof d1),
              member_text(c->v, k, i, m1, sizeof m1), dim_text(dj, d2, sizeof d2), member_text(c->v, k, j, m2, sizeof m2),
              k == ARG_COORD ? "over rotations and over translations" : "terms of different units");
}

/* sum(x in SET: body) over the members; drops a member whose body reads a quantity through x
 * that the builder does not have */
static int pt_sum(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  const TrackExprVars *v = c->v;
  int n = set_span(v, e->set), k = 0, first = -1, rc = TE_OK;
  Sx *terms = hl_calloc((size_t)n + 1, sizeof *terms);
  if (!terms) return fail(c, TE_ERR, e, "out of memory");
  *dim = e->dim;
  for (int i = 0; i < n; i++) {
    if (!set_has(v, e->set, i)) continue;
    Bind nb = {e->var, e->set, i, b};
    HlDim d;
    rc = pt(c, e->args[0], &nb, &terms[k], &d);
    if (rc == TE_NA && c->na_var == e->var) {
      rc = TE_OK;
      continue;
    }
    if (rc) break;
    if (first >= 0 && !dim_eq(d, *dim)) {
      rc = sum_dim_fail(c, e, first, *dim, i, d);
      break;
    }
    if (first < 0) first = i, *dim = d;
    k++;
  }
  if (!rc) *out = sx_sum(v->g, (uint32_t)k, terms);
  hl_free(terms);
  return rc;
}

/* sum over a list, unrolled by the language: drops summands that read a missing quantity */
static int pt_addn(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  Sx *terms = hl_calloc((size_t)e->nargs + 1, sizeof *terms);
  if (!terms) return fail(c, TE_ERR, e, "out of memory");
  int k = 0, rc = TE_OK;
  *dim = e->dim;
  for (uint32_t i = 0; i < e->nargs; i++) {
    HlDim d;
    rc = pt(c, e->args[i], b, &terms[k], &d);
    if (rc == TE_NA) {
      rc = TE_OK;
      continue;
    }
    if (rc) break;
    if (k && !dim_eq(d, *dim)) {
      rc = dim_fail(c, e->args[i], "cannot add %s and %s", *dim, d);
      break;
    }
    *dim = d;
    k++;
  }
  if (!rc) *out = sx_sum(c->v->g, (uint32_t)k, terms);
  hl_free(terms);
  return rc;
}

/* x^p, p a constant: whole powers up to 16 by repeated squaring (exact, cheap derivatives) */
static Sx power(Sx x, double p) {
  if (p == floor(p) && fabs(p) <= 16) {
    unsigned k = (unsigned)fabs(p);
    Sx r = sx_c(x, 1), base = x;
    for (; k; k >>= 1) {
      if (k & 1) r = sx_mul(r, base);
      if (k > 1) base = sx_sq(base);
    }
    return p < 0 ? sx_cdiv(1, r) : r;
  }
  return sx_powc(x, p);
}

static int pt(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  const TrackExprVars *v = c->v;
  if (is_quantity(e->op)) return quantity(c, e, b, out, dim);
  Sx x, y;
  HlDim dx, dy;
  int rc;
  switch (e->op) {
  case HL_EX_CONST:
    *out = sx_num(v->g, e->value), *dim = e->dim;
    return TE_OK;
  case HL_EX_INDEX: {
    const Bind *k = b;
    for (; k && k->var != e->var; k = k->up) {}
    if (!k) return fail(c, TE_ERR, e, "'%s' is not bound by an enclosing sum", e->var_name ? e->var_name : "?");
    if (k->set != HL_SET_GRF_COMPONENTS && k->set != HL_SET_RESERVES)
      return fail(c, TE_ERR, e, "'%s' stands for a member of %s, not a number: use it as the argument of a quantity such as q(%s)",
                  e->var_name ? e->var_name : "?", plan_set_name(k->set), e->var_name ? e->var_name : "?");
    *out = sx_num(v->g, k->member), *dim = dim3(0, 0, 0);
    return TE_OK;
  }
  case HL_EX_SUM: return pt_sum(c, e, b, out, dim);
  case HL_EX_ADDN: return pt_addn(c, e, b, out, dim);
  case HL_EX_INTEGRAL:
    return fail(c, TE_ERR, e, "integral(...) can only stand at the top of a cost term (a constant times integral(...), or a sum of such)");
  case HL_EX_LE: case HL_EX_GE: case HL_EX_EQ:
    return fail(c, TE_ERR, e, "a comparison (%s) can only be a whole constraint", plan_expr_op_name(e->op));
  case HL_EX_BOUND_SCALE: {
    const HlExpr *a = e->args[0];
    if (!is_quantity(a->op)) return fail(c, TE_ERR, e, "bound_scale needs a variable such as qddot(c)");
    if ((rc = pt(c, a, b, &x, dim))) return rc;
    double s = 0;
    char buf[96];
    if (!v->bound_scale || v->bound_scale(v->ud, x, &s) != 0) {
      sx_print(x, buf, sizeof buf);
      return fail(c, TE_ERR, e, "bound_scale(%s): %s is not a bounded variable of this problem", plan_expr_op_name(a->op), buf);
    }
    if (!(s > 0) || !isfinite(s)) {
      sx_print(x, buf, sizeof buf);
      return fail(c, TE_ERR, e, "bound_scale(%s): the bounds of %s give scale %g (expected finite and > 0)", plan_expr_op_name(a->op), buf, s);
    }
    *out = sx_num(v->g, s);
    return TE_OK;
  }
  case HL_EX_NEG: case HL_EX_ABS: case HL_EX_SQRT: case HL_EX_EXP: case HL_EX_LOG: case HL_EX_SIN: case HL_EX_COS:
    if ((rc = pt(c, e->args[0], b, &x, &dx))) return rc;
    *dim = dx;
    if (e->op == HL_EX_NEG) *out = sx_neg(x);
    else if (e->op == HL_EX_ABS) *out = sx_fabs(x);
    else if (e->op == HL_EX_SQRT) {
      for (int i = 0; i < HL_NDIM; i++) {
        if (dx.e[i] % 2) return dim_fail1(c, e, "sqrt of %s: the unit has no square root", dx, 0);
        dim->e[i] = (int8_t)(dx.e[i] / 2);
      }
      *out = sx_sqrt(x);
    } else {
      if (!dim_plain(dx))
        return dim_fail1(c, e, e->op == HL_EX_EXP ? "exp needs a plain number, found %s" : e->op == HL_EX_LOG ? "log needs a plain number, found %s"
                             : e->op == HL_EX_SIN ? "sin needs a plain number, found %s" : "cos needs a plain number, found %s", dx, 0);
      *out = e->op == HL_EX_EXP ? sx_exp(x) : e->op == HL_EX_LOG ? sx_log(x) : e->op == HL_EX_SIN ? sx_sin(x) : sx_cos(x);
    }
    return TE_OK;
  case HL_EX_POW: {
    const HlExpr *pe = e->args[1];
    if (pe->op != HL_EX_CONST || !dim_plain(pe->dim)) return fail(c, TE_ERR, pe, "the exponent must be a plain constant");
    if ((rc = pt(c, e->args[0], b, &x, &dx))) return rc;
    double p = pe->value;
    if (!dim_plain(dx) && (p != floor(p) || fabs(p) > 100)) return dim_fail1(c, e, "%s can only be raised to a whole power, found %g", dx, p);
    if (!dim_comb(dim3(0, 0, 0), dx, dim_plain(dx) ? 0 : (int)p, dim)) return fail(c, TE_ERR, e, "unit power too large");
    *out = power(x, p);
    return TE_OK;
  }
  case HL_EX_ADD: case HL_EX_SUB: case HL_EX_MUL: case HL_EX_DIV: case HL_EX_MIN: case HL_EX_MAX:
    if ((rc = pt(c, e->args[0], b, &x, &dx)) || (rc = pt(c, e->args[1], b, &y, &dy))) return rc;
    if (e->op == HL_EX_MUL || e->op == HL_EX_DIV) {
      if (!dim_comb(dx, dy, e->op == HL_EX_MUL ? 1 : -1, dim)) return fail(c, TE_ERR, e, "unit power too large");
      *out = e->op == HL_EX_MUL ? sx_mul(x, y) : sx_div(x, y);
      return TE_OK;
    }
    if (!dim_eq(dx, dy))
      return dim_fail(c, e, e->op == HL_EX_ADD ? "cannot add %s and %s" : e->op == HL_EX_SUB ? "cannot subtract %s and %s" : "cannot compare %s and %s", dx, dy);
    *dim = dx;
    *out = e->op == HL_EX_ADD ? sx_add(x, y) : e->op == HL_EX_SUB ? sx_sub(x, y) : e->op == HL_EX_MIN ? sx_fmin(x, y) : sx_fmax(x, y);
    return TE_OK;
  default:
    return fail(c, TE_ERR, e, "cannot compile '%s' here", plan_expr_op_name(e->op));
  }
}

/* ---- integrated terms --------------------------------------------------------------------- */
static int has_integral(const HlExpr *e) { return plan_expr_has_op(e, HL_EX_INTEGRAL); }

/* A constant factor (no model quantity): its value as an Sx constant. */
static int factor(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  int rc = pt(c, e, b, out, dim);
  if (rc) return rc;
  if (!sx_is_const(*out, NULL))
    return fail(c, TE_ERR, e, "the factor of an integral must be a constant (a weight), but this reads model quantities: move it inside integral(...)");
  return TE_OK;
}

static int term(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim);

static int not_term(Cx *c, const HlExpr *e) {
  char txt[96];
  char *t = plan_expr_text(e, NULL);
  snprintf(txt, sizeof txt, "%s", t ? t : plan_expr_op_name(e->op));
  hl_free(t);
  if (e->op == HL_EX_CONST)
    return fail(c, TE_ERR, e, "expected a constant times integral(...) (or a sum of such), found the plain number %s; a constant term does not change the solution", txt);
  return fail(c, TE_ERR, e, "expected a constant times integral(...) (or a sum of such), found %s", txt);
}

/* the integrand of a sum of integrated terms (list sums drop terms that read missing quantities,
 * set sums members read through their variable) */
static int term_sum(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  const TrackExprVars *v = c->v;
  int set = e->op == HL_EX_SUM, n = set ? set_span(v, e->set) : (int)e->nargs, k = 0, rc = TE_OK;
  Sx *terms = hl_calloc((size_t)n + 1, sizeof *terms);
  if (!terms) return fail(c, TE_ERR, e, "out of memory");
  *dim = dim3(0, 0, 1);
  for (int i = 0; i < n; i++) {
    if (set && !set_has(v, e->set, i)) continue;
    Bind nb = {e->var, e->set, i, b};
    HlDim d;
    rc = set ? term(c, e->args[0], &nb, &terms[k], &d) : term(c, e->args[i], b, &terms[k], &d);
    if (rc == TE_NA && (!set || c->na_var == e->var)) {
      rc = TE_OK;
      continue;
    }
    if (rc) break;
    if (k && !dim_eq(d, *dim)) {
      rc = dim_fail(c, e, "cannot add terms of %s and %s", *dim, d);
      break;
    }
    *dim = d;
    k++;
  }
  if (!rc) *out = sx_sum(v->g, (uint32_t)k, terms);
  hl_free(terms);
  return rc;
}

static int term(Cx *c, const HlExpr *e, const Bind *b, Sx *out, HlDim *dim) {
  Sx x, y;
  HlDim dx, dy;
  int rc;
  switch (e->op) {
  case HL_EX_INTEGRAL:
    if (has_integral(e->args[0])) return fail(c, TE_ERR, e->args[0], "integral(...) inside integral(...)");
    if ((rc = pt(c, e->args[0], b, out, &dx))) return rc;
    if (!dim_comb(dx, dim3(0, 0, 1), 1, dim)) return fail(c, TE_ERR, e, "unit power too large");
    return TE_OK;
  case HL_EX_NEG:
    if ((rc = term(c, e->args[0], b, &x, dim))) return rc;
    *out = sx_neg(x);
    return TE_OK;
  case HL_EX_MUL: {
    int ia = has_integral(e->args[0]), ib = has_integral(e->args[1]);
    if (ia && ib) return fail(c, TE_ERR, e, "a product of two integrals cannot be transcribed (expected a constant times integral(...))");
    if (!ia && !ib) break;
    if ((rc = term(c, e->args[ia ? 0 : 1], b, &x, &dx)) || (rc = factor(c, e->args[ia ? 1 : 0], b, &y, &dy))) return rc;
    if (!dim_comb(dx, dy, 1, dim)) return fail(c, TE_ERR, e, "unit power too large");
    *out = sx_mul(y, x);
    return TE_OK;
  }
  case HL_EX_DIV:
    if (has_integral(e->args[1])) return fail(c, TE_ERR, e->args[1], "cannot divide by an integral (expected a constant divisor)");
    if (!has_integral(e->args[0])) break;
    if ((rc = term(c, e->args[0], b, &x, &dx)) || (rc = factor(c, e->args[1], b, &y, &dy))) return rc;
    if (!dim_comb(dx, dy, -1, dim)) return fail(c, TE_ERR, e, "unit power too large");
    *out = sx_div(x, y);
    return TE_OK;
  case HL_EX_ADD: case HL_EX_SUB:
    for (int i = 0; i < 2; i++)
      if (!has_integral(e->args[i])) return term(c, e->args[i], b, &x, &dx); /* reports the part */
    if ((rc = term(c, e->args[0], b, &x, &dx)) || (rc = term(c, e->args[1], b, &y, &dy))) return rc;
    if (!dim_eq(dx, dy)) return dim_fail(c, e, "cannot add terms of %s and %s", dx, dy);
    *dim = dx;
    *out = e->op == HL_EX_ADD ? sx_add(x, y) : sx_sub(x, y);
    return TE_OK;
  case HL_EX_ADDN:
  case HL_EX_SUM:
    if (has_integral(e)) return term_sum(c, e, b, out, dim);
    break;
  default:
    break;
  }
  return not_term(c, e);
}

/* ---- public -------------------------------------------------------------------------------- */
static int graph_ok(Cx *c, const HlExpr *e) {
  if (sx_graph_status(c->v->g) == 0) return TE_OK;
  return fail(c, TE_ERR, e, "expression graph: %s", sx_graph_error(c->v->g));
}

static int check_vars(const TrackExprVars *v, HlError *err) {
  if (v && v->g) return 0;
  return hl_error(err, HL_ERR_INTERNAL, "track_expr: no expression graph");
}

int track_expr_cost(const HlProblem *p, const TrackExprVars *v, TrackExprTerm *out, HlError *err) {
  if (check_vars(v, err)) return HL_ERR_INTERNAL;
  char what[256];
  Cx c = {v, what, err, 0};
  for (size_t i = 0; i < p->ncosts; i++) {
    const HlCostTerm *t = &p->costs[i];
    snprintf(what, sizeof what, "cost.%s", t->name ? t->name : "?");
    HlDim d;
    Sx x;
    if (term(&c, t->expr, NULL, &x, &d) || graph_ok(&c, t->expr)) return HL_ERR_INPUT;
    if (!dim_eq(d, dim3(0, 0, 1))) {
      char d1[64];
      return fail(&c, TE_ERR, t->expr, "the term is %s once the model's members are filled in (expected s: the integral of a plain number)", dim_text(d, d1, sizeof d1));
    }
    out[i].name = t->name;
    out[i].integrand = x;
  }
  hl_error_clear(err);
  return (int)p->ncosts;
}

int track_expr_path(const HlProblem *p, const TrackExprVars *v, TrackExprPath *out, HlError *err) {
  if (check_vars(v, err)) return HL_ERR_INTERNAL;
  char what[256];
  Cx c = {v, what, err, 0};
  for (size_t i = 0; i < p->nconstraints; i++) {
    const HlConstraint *k = &p->constraints[i];
    const HlExpr *e = k->expr;
    snprintf(what, sizeof what, "constraints.%s", k->name ? k->name : "?");
    if (e->op != HL_EX_LE && e->op != HL_EX_GE && e->op != HL_EX_EQ)
      return fail(&c, TE_ERR, e, "expected a comparison (a <= b, a >= b or a == b)");
    if (has_integral(e)) return fail(&c, TE_ERR, e, "constraints hold at every mesh point: integral(...) is not allowed in them");
    Sx a, b;
    HlDim da, db;
    double ka, kb;
    if (pt(&c, e->args[0], NULL, &a, &da) || pt(&c, e->args[1], NULL, &b, &db)) return HL_ERR_INPUT;
    if (!dim_eq(da, db)) return dim_fail(&c, e, "cannot compare %s and %s", da, db);
    int ca = sx_is_const(a, &ka), cb = sx_is_const(b, &kb);
    if (ca && cb) return fail(&c, TE_ERR, e, "both sides are constants: the constraint does not involve the solution");
    HlExprOp op = e->op;
    double k0 = 0;
    Sx g;
    if (cb) g = a, k0 = kb;
    else if (ca) g = b, k0 = ka, op = op == HL_EX_LE ? HL_EX_GE : op == HL_EX_GE ? HL_EX_LE : op;
    else g = sx_sub(a, b);
    if (graph_ok(&c, e)) return HL_ERR_INPUT;
    out[i].name = k->name;
    out[i].g = g;
    out[i].lb = op == HL_EX_LE ? -INFINITY : k0;
    out[i].ub = op == HL_EX_GE ? INFINITY : k0;
  }
  hl_error_clear(err);
  return (int)p->nconstraints;
}

int track_expr_eval(const HlExpr *e, const TrackExprVars *v, Sx *out, HlError *err) {
  if (check_vars(v, err)) return HL_ERR_INTERNAL;
  Cx c = {v, NULL, err, 0};
  HlDim d;
  if (pt(&c, e, NULL, out, &d) || graph_ok(&c, e)) return HL_ERR_INPUT;
  return 0;
}
