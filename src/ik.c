/* ik.c: the inverse-kinematics solver: the compiled marker/coordinate residual with its exact
 * Jacobian, and a bounded Levenberg-Marquardt solve per frame (see ik.h, docs/IK.md). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ik.h"

struct IkSolver {
  Arena arena;
  const ModelTree *t;
  const OsimModel *m;
  int n;              /* model coordinates */
  int nf;             /* free coordinates */
  int *fidx;          /* nf: the model coordinate of free variable k */
  int *freeof;        /* n: free index of a coordinate, -1 when not free */
  double *lo, *hi;    /* nf: bounds (+-inf when not clamped) */
  double *qfix;       /* n: values of the coordinates that are not free (locked) */
  int nm;             /* marker tasks */
  const char **mname; /* nm */
  double *mw;         /* nm: weights */
  int nct;            /* coordinate tasks */
  int *ct_coord;      /* nct */
  double *ct_w, *ct_val; /* nct: weight, value (default or manual) */
  IkValueKind *ct_kind;  /* nct */
  uint32_t nr;        /* residual rows: 3 nm marker coordinates, then the n coordinates */
  SxFunc *f;          /* (x[nf], qfix[n]) -> r[nr], jac[nnz] (CSC pattern jp) */
  uint32_t nnz;
  uint32_t *rowptr;   /* nr+1: CSR view of the Jacobian pattern */
  uint32_t *rcol;     /* nnz: column of each CSR entry */
  uint32_t *rpos;     /* nnz: position of that entry in the CSC value array */
  double *work;       /* sx_func_work(f) */
  double *r0, *j0, *r1, *j1; /* current and trial outputs */
  double *rw, *tg;    /* nr: row weights and targets of the frame */
  double *x, *xt, *xb, *g, *H, *A, *d; /* nf, nf, nf, nf, nf^2, nf^2, nf */
  int *fixed;         /* nf: variable held at a bound in this iteration */
  int yaw;            /* free index of the ground joint's rotation about the vertical, -1 */
  double accuracy;
  int max_iter, restarts;
};

IkSolver *ik_free(IkSolver *s) {
  if (!s) return NULL;
  sx_func_free(s->f);
  arena_free(&s->arena);
  hl_free(s);
  return NULL;
}

const ModelTree *ik_tree(const IkSolver *s) { return s->t; }
int ik_nmarkers(const IkSolver *s) { return s->nm; }
const char *ik_marker_name(const IkSolver *s, int i) { return i >= 0 && i < s->nm ? s->mname[i] : NULL; }
int ik_nfree(const IkSolver *s) { return s->nf; }
int ik_is_free(const IkSolver *s, int c) { return c >= 0 && c < s->n && s->freeof[c] >= 0; }

int ik_set_locked(IkSolver *s, int c, double v, HlError *err) {
  if (c < 0 || c >= s->n || !s->m->coords[c].locked)
    return hl_error(err, HL_ERR_INPUT, "coordinate %d is not a locked coordinate of the model", c);
  s->qfix[c] = v;
  return HL_OK;
}

static int find_marker(const OsimModel *m, const char *name) {
  for (int i = 0; i < m->nmarkers; i++)
    if (strcmp(m->markers[i].name, name) == 0) return i;
  return -1;
}

static void *alloc(IkSolver *s, size_t n, size_t sz, int *bad) {
  void *p = arena_calloc(&s->arena, n ? n : 1, sz);
  if (!p) *bad = 1;
  return p;
}

/* The residual function r(x, qfix) = [marker positions; coordinates] and its Jacobian in one
 * tape (shared subexpressions evaluated once). */
static int build(IkSolver *s, const int *mk, HlError *err) {
  const ModelTree *t = s->t;
  int n = s->n, nf = s->nf, nm = s->nm;
  int st = HL_ERR_NOMEM;
  SxGraph *g = sx_graph_new(), *g2 = NULL;
  SxFunc *f0 = NULL, *jf = NULL;
  Arena a;
  arena_init(&a);
  Sx *x = arena_calloc(&a, (size_t)nf + 1, sizeof(Sx)), *qf = arena_calloc(&a, (size_t)n + 1, sizeof(Sx));
  Sx *q = arena_calloc(&a, (size_t)n + 1, sizeof(Sx)), *r = arena_calloc(&a, s->nr + 1, sizeof(Sx));
  if (!g || !x || !qf || !q || !r) goto done;
  sx_sym_vec(g, "x", (uint32_t)nf, x);
  sx_sym_vec(g, "qfix", (uint32_t)n, qf);
  for (int c = 0; c < n; c++) q[c] = s->freeof[c] >= 0 ? x[s->freeof[c]] : qf[c];
  model_couple(t, q, NULL, NULL);
  ModelKin k;
  if ((st = model_kin(t, g, q, NULL, NULL, &a, &k, err)) != 0) goto done;
  for (int i = 0; i < nm; i++) {
    const OsimMarker *M = &s->m->markers[mk[i]];
    SxV3 p = model_station_pos(&k, M->body, sx_v3_num(g, M->location[0], M->location[1], M->location[2]));
    r[3 * i] = p.x, r[3 * i + 1] = p.y, r[3 * i + 2] = p.z;
  }
  for (int c = 0; c < n; c++) r[3 * nm + c] = q[c];
  SxVec in[2] = {{"x", (uint32_t)nf, x}, {"qfix", (uint32_t)n, qf}};
  SxVec out0 = {"r", s->nr, r};
  st = HL_ERR_INTERNAL;
  if (!(f0 = sx_func_new("ik_residual", 2, in, 1, &out0, err))) goto done;
  if (!(jf = sx_func_jacobian(f0, 0, 0, err))) goto done;
  const SxCsc *jp = sx_func_out_sparsity(jf, 0);
  s->nnz = jp->nnz;
  /* one function with both outputs: replay both tapes into a fresh graph */
  st = HL_ERR_NOMEM;
  if (!(g2 = sx_graph_new())) goto done;
  Sx *x2 = arena_calloc(&a, (size_t)nf + 1, sizeof(Sx)), *q2 = arena_calloc(&a, (size_t)n + 1, sizeof(Sx));
  Sx *r2 = arena_calloc(&a, s->nr + 1, sizeof(Sx)), *j2 = arena_calloc(&a, (size_t)s->nnz + 1, sizeof(Sx));
  if (!x2 || !q2 || !r2 || !j2) goto done;
  sx_sym_vec(g2, "x", (uint32_t)nf, x2);
  sx_sym_vec(g2, "qfix", (uint32_t)n, q2);
  const Sx *args[2] = {x2, q2};
  Sx *o0[1] = {r2}, *o1[1] = {j2};
  st = HL_ERR_INTERNAL;
  if (sx_func_call(f0, g2, args, o0) || sx_func_call(jf, g2, args, o1)) {
    st = hl_error(err, HL_ERR_INTERNAL, "inverse kinematics: replaying the residual tapes: %s", sx_graph_error(g2));
    goto done;
  }
  SxVec in2[2] = {{"x", (uint32_t)nf, x2}, {"qfix", (uint32_t)n, q2}};
  SxVec out2[2] = {{"r", s->nr, r2}, {"jac", s->nnz, j2}};
  if (!(s->f = sx_func_new("ik", 2, in2, 2, out2, err))) goto done;
  /* CSR view of the pattern: rows with their columns and value positions */
  int bad = 0;
  s->rowptr = alloc(s, s->nr + 1, sizeof *s->rowptr, &bad);
  s->rcol = alloc(s, s->nnz, sizeof *s->rcol, &bad);
  s->rpos = alloc(s, s->nnz, sizeof *s->rpos, &bad);
  st = HL_ERR_NOMEM;
  if (bad) goto done;
  for (uint32_t p = 0; p < jp->nnz; p++) s->rowptr[jp->row[p] + 1]++;
  for (uint32_t i = 0; i < s->nr; i++) s->rowptr[i + 1] += s->rowptr[i];
  uint32_t *fill = arena_calloc(&a, s->nr + 1, sizeof *fill);
  if (!fill) goto done;
  for (uint32_t j = 0; j < jp->ncol; j++)
    for (uint32_t p = jp->colptr[j]; p < jp->colptr[j + 1]; p++) {
      uint32_t i = jp->row[p], at = s->rowptr[i] + fill[i]++;
      s->rcol[at] = j, s->rpos[at] = p;
    }
  st = HL_OK;
done:
  if (st == HL_ERR_NOMEM) hl_error(err, HL_ERR_NOMEM, "out of memory");
  sx_func_free(f0);
  sx_func_free(jf);
  sx_graph_free(g);
  sx_graph_free(g2);
  arena_free(&a);
  return st;
}

/* o = R v for R given by body-fixed X-Y-Z Euler angles r (an OsimOffset's orientation). */
static void euler_mulv(const double r[3], const double v[3], double o[3]) {
  double c1 = cos(r[0]), s1 = sin(r[0]), c2 = cos(r[1]), s2 = sin(r[1]), c3 = cos(r[2]), s3 = sin(r[2]);
  double M[9] = {c2 * c3, -c2 * s3, s2, c1 * s3 + s1 * s2 * c3, c1 * c3 - s1 * s2 * s3, -s1 * c2,
                 s1 * s3 - c1 * s2 * c3, s1 * c3 + c1 * s2 * s3, c1 * c2};
  for (int i = 0; i < 3; i++) o[i] = M[3 * i] * v[0] + M[3 * i + 1] * v[1] + M[3 * i + 2] * v[2];
}

/* The free rotational coordinate of a joint on ground whose axis is closest to the vertical
 * (gravity, or y when the model has none): the heading a cold start turns. */
static int find_yaw(const IkSolver *s) {
  const OsimModel *m = s->m;
  double gv[3] = {m->gravity[0], m->gravity[1], m->gravity[2]};
  double gn = sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
  if (!(gn > 0)) gv[0] = 0, gv[1] = 1, gv[2] = 0, gn = 1;
  int best = -1;
  double bd = 0.7;
  for (int j = 0; j < m->njoints; j++) {
    const OsimJoint *J = &m->joints[j];
    if (J->parent != 0) continue;
    for (int k = 0; k < 3; k++) {
      int c = J->axes[k].coord;
      if (c < 0 || s->freeof[c] < 0 || m->coords[c].motion != OSIM_MOTION_ROTATIONAL) continue;
      double a[3];
      euler_mulv(J->in_parent.r, J->axes[k].axis, a);
      double d = fabs(a[0] * gv[0] + a[1] * gv[1] + a[2] * gv[2]) / gn;
      if (d > bd) bd = d, best = s->freeof[c];
    }
  }
  return best;
}

int ik_new(const ModelTree *t, const IkTasks *tk, IkSolver **out, HlError *err) {
  *out = NULL;
  const OsimModel *m = t->osim;
  IkSolver *s = hl_calloc(1, sizeof *s);
  if (!s) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  arena_init(&s->arena);
  s->t = t, s->m = m, s->n = t->ncoords;
  s->accuracy = tk->accuracy > 0 ? tk->accuracy : 1e-8;
  s->max_iter = tk->max_iter > 0 ? tk->max_iter : 200;
  s->restarts = tk->restarts < 0 ? 0 : tk->restarts == 0 ? 3 : tk->restarts;
  int n = s->n, bad = 0, st = HL_ERR_NOMEM;
  int *mk = NULL;
  s->freeof = alloc(s, (size_t)n, sizeof(int), &bad);
  s->fidx = alloc(s, (size_t)n, sizeof(int), &bad);
  s->qfix = alloc(s, (size_t)n, sizeof(double), &bad);
  if (bad) goto fail;
  for (int c = 0; c < n; c++) {
    const OsimCoordinate *C = &m->coords[c];
    s->qfix[c] = C->default_value;
    s->freeof[c] = -1;
    if (!C->locked && t->coupled[c] < 0) s->freeof[c] = s->nf, s->fidx[s->nf++] = c;
  }
  s->lo = alloc(s, (size_t)s->nf, sizeof(double), &bad);
  s->hi = alloc(s, (size_t)s->nf, sizeof(double), &bad);
  if (bad) goto fail;
  for (int k = 0; k < s->nf; k++) {
    const OsimCoordinate *C = &m->coords[s->fidx[k]];
    int cl = C->clamped && C->range[0] <= C->range[1];
    s->lo[k] = cl ? C->range[0] : -INFINITY;
    s->hi[k] = cl ? C->range[1] : INFINITY;
  }
  /* marker tasks (weight 0 kept in the list, left out of every frame) */
  s->nm = tk->nmarkers;
  s->mname = alloc(s, (size_t)s->nm, sizeof(char *), &bad);
  s->mw = alloc(s, (size_t)s->nm, sizeof(double), &bad);
  mk = hl_calloc((size_t)s->nm + 1, sizeof *mk);
  if (bad || !mk) goto fail;
  for (int i = 0; i < s->nm; i++) {
    const IkMarkerTask *T = &tk->markers[i];
    if (!T->name || (mk[i] = find_marker(m, T->name)) < 0) {
      st = hl_error(err, HL_ERR_REF, "%s: the IK task's marker '%s' is not in the model's marker set", m->file,
                    T->name ? T->name : "(null)");
      goto fail;
    }
    for (int j = 0; j < i; j++)
      if (mk[j] == mk[i]) {
        st = hl_error(err, HL_ERR_INPUT, "marker '%s' has two IK tasks", T->name);
        goto fail;
      }
    if (!(T->weight >= 0) || isinf(T->weight)) {
      st = hl_error(err, HL_ERR_INPUT, "marker '%s': IK task weight %g must be finite and >= 0", T->name, T->weight);
      goto fail;
    }
    if (!(s->mname[i] = arena_strdup(&s->arena, T->name))) goto fail;
    s->mw[i] = T->weight;
  }
  /* coordinate tasks */
  s->nct = tk->ncoords;
  s->ct_coord = alloc(s, (size_t)s->nct, sizeof(int), &bad);
  s->ct_w = alloc(s, (size_t)s->nct, sizeof(double), &bad);
  s->ct_val = alloc(s, (size_t)s->nct, sizeof(double), &bad);
  s->ct_kind = alloc(s, (size_t)s->nct, sizeof(IkValueKind), &bad);
  if (bad) goto fail;
  for (int i = 0; i < s->nct; i++) {
    const IkCoordTask *T = &tk->coords[i];
    int c = T->name ? osim_find_coord(m, T->name) : -1;
    if (c < 0) {
      st = hl_error(err, HL_ERR_REF, "%s: the IK task's coordinate '%s' is not in the model", m->file,
                    T->name ? T->name : "(null)");
      goto fail;
    }
    if (!(T->weight >= 0) || isinf(T->weight)) {
      st = hl_error(err, HL_ERR_INPUT, "coordinate '%s': IK task weight %g must be finite and >= 0", T->name, T->weight);
      goto fail;
    }
    if (T->kind == IK_VALUE_MANUAL && !isfinite(T->value)) {
      st = hl_error(err, HL_ERR_INPUT, "coordinate '%s': the IK task's manual value is not a number", T->name);
      goto fail;
    }
    s->ct_coord[i] = c, s->ct_w[i] = T->weight, s->ct_kind[i] = T->kind;
    s->ct_val[i] = T->kind == IK_VALUE_MANUAL ? T->value : m->coords[c].default_value;
  }
  s->nr = (uint32_t)(3 * s->nm + n);
  if ((st = build(s, mk, err)) != 0) goto fail;
  hl_free(mk), mk = NULL;
  size_t nf = (size_t)s->nf;
  s->work = alloc(s, sx_func_work(s->f), sizeof(double), &bad);
  s->r0 = alloc(s, s->nr, sizeof(double), &bad), s->r1 = alloc(s, s->nr, sizeof(double), &bad);
  s->j0 = alloc(s, s->nnz, sizeof(double), &bad), s->j1 = alloc(s, s->nnz, sizeof(double), &bad);
  s->rw = alloc(s, s->nr, sizeof(double), &bad), s->tg = alloc(s, s->nr, sizeof(double), &bad);
  s->x = alloc(s, nf, sizeof(double), &bad), s->xt = alloc(s, nf, sizeof(double), &bad);
  s->xb = alloc(s, nf, sizeof(double), &bad), s->g = alloc(s, nf, sizeof(double), &bad);
  s->d = alloc(s, nf, sizeof(double), &bad), s->fixed = alloc(s, nf, sizeof(int), &bad);
  s->H = alloc(s, nf * nf, sizeof(double), &bad), s->A = alloc(s, nf * nf, sizeof(double), &bad);
  st = HL_ERR_NOMEM;
  if (bad) goto fail;
  s->yaw = find_yaw(s);
  *out = s;
  return HL_OK;
fail:
  if (st == HL_ERR_NOMEM) hl_error(err, HL_ERR_NOMEM, "out of memory");
  hl_free(mk);
  ik_free(s);
  return st;
}

int ik_compile(IkSolver *s, const SxCodegenOpts *opts, HlError *err) { return sx_func_compile(s->f, opts, err); }

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* r, J at x; returns the weighted cost (NaN when the model gives NaN). */
static double evaluate(IkSolver *s, const double *x, double *r, double *J) {
  const double *in[2] = {x, s->qfix};
  double *o[2] = {r, J};
  sx_func_eval(s->f, in, o, s->work);
  double c = 0;
  for (uint32_t i = 0; i < s->nr; i++)
    if (s->rw[i] > 0) {
      double e = r[i] - s->tg[i];
      c += s->rw[i] * e * e;
    }
  return c;
}

/* g = J^T W e, H = J^T W J (full symmetric, nf x nf). */
static void normal_eq(IkSolver *s, const double *r, const double *J) {
  int nf = s->nf;
  memset(s->g, 0, (size_t)nf * sizeof *s->g);
  memset(s->H, 0, (size_t)nf * nf * sizeof *s->H);
  for (uint32_t i = 0; i < s->nr; i++) {
    double w = s->rw[i];
    if (!(w > 0)) continue;
    double e = r[i] - s->tg[i];
    for (uint32_t p = s->rowptr[i]; p < s->rowptr[i + 1]; p++) {
      uint32_t a = s->rcol[p];
      double va = w * J[s->rpos[p]];
      s->g[a] += va * e;
      for (uint32_t q = s->rowptr[i]; q <= p; q++) s->H[a * nf + s->rcol[q]] += va * J[s->rpos[q]];
    }
  }
  for (int a = 0; a < nf; a++)
    for (int b = 0; b < a; b++) {
      double v = s->H[a * nf + b] + s->H[b * nf + a]; /* CSR columns are ascending: one of them is 0 */
      s->H[a * nf + b] = s->H[b * nf + a] = v;
    }
}

/* In-place Cholesky of the rows/columns of A (nf x nf) not marked in skip; a pivot below
 * tol * its diagonal entry's scale counts as zero: returns how many did (0: positive definite). */
static int cholesky(int n, double *A, const int *skip, double tol) {
  int small = 0;
  for (int j = 0; j < n; j++) {
    if (skip[j]) continue;
    double d = A[j * n + j], scale = d;
    for (int k = 0; k < j; k++)
      if (!skip[k]) d -= A[j * n + k] * A[j * n + k];
    if (!(d > tol * scale) || !(d > 0)) {
      small++;
      d = scale > 0 ? scale * 1e300 : 1e300; /* an undetermined direction gets no step */
    }
    double l = sqrt(d);
    A[j * n + j] = l;
    for (int i = j + 1; i < n; i++) {
      if (skip[i]) continue;
      double v = A[i * n + j];
      for (int k = 0; k < j; k++)
        if (!skip[k]) v -= A[i * n + k] * A[j * n + k];
      A[i * n + j] = v / l;
    }
  }
  return small;
}

static void chol_solve(int n, const double *L, const int *skip, double *x) {
  for (int i = 0; i < n; i++) {
    if (skip[i]) { x[i] = 0; continue; }
    double v = x[i];
    for (int k = 0; k < i; k++)
      if (!skip[k]) v -= L[i * n + k] * x[k];
    x[i] = v / L[i * n + i];
  }
  for (int i = n - 1; i >= 0; i--) {
    if (skip[i]) continue;
    double v = x[i];
    for (int k = i + 1; k < n; k++)
      if (!skip[k]) v -= L[k * n + i] * x[k];
    x[i] = v / L[i * n + i];
  }
}

/* Bounded Levenberg-Marquardt from s->x: returns the final cost, s->x the solution and s->r0/j0
 * its outputs; *iters and *conv report the run. */
static double lm(IkSolver *s, int *iters, int *conv) {
  int nf = s->nf;
  for (int k = 0; k < nf; k++) s->x[k] = clampd(s->x[k], s->lo[k], s->hi[k]);
  double cost = evaluate(s, s->x, s->r0, s->j0), lambda = 1e-3;
  *conv = 0;
  int it = 0;
  if (!isfinite(cost)) return cost;
  for (; it < s->max_iter; it++) {
    normal_eq(s, s->r0, s->j0);
    double hmax = 0;
    for (int k = 0; k < nf; k++) {
      double h = s->H[k * nf + k];
      if (h > hmax) hmax = h;
      s->fixed[k] = (s->x[k] <= s->lo[k] && s->g[k] > 0) || (s->x[k] >= s->hi[k] && s->g[k] < 0);
    }
    int accepted = 0;
    double step = 0;
    while (!accepted && lambda < 1e12) {
      memcpy(s->A, s->H, (size_t)nf * nf * sizeof *s->A);
      for (int k = 0; k < nf; k++) s->A[k * nf + k] += lambda * s->H[k * nf + k] + 1e-12 * hmax + 1e-300;
      cholesky(nf, s->A, s->fixed, 1e-14);
      for (int k = 0; k < nf; k++) s->d[k] = -s->g[k];
      chol_solve(nf, s->A, s->fixed, s->d);
      step = 0;
      for (int k = 0; k < nf; k++) {
        s->xt[k] = clampd(s->x[k] + s->d[k], s->lo[k], s->hi[k]);
        double dd = fabs(s->xt[k] - s->x[k]);
        if (dd > step) step = dd;
      }
      double ct = evaluate(s, s->xt, s->r1, s->j1);
      if (isfinite(ct) && ct <= cost) {
        accepted = 1;
        cost = ct;
        double *t;
        t = s->x, s->x = s->xt, s->xt = t;
        t = s->r0, s->r0 = s->r1, s->r1 = t;
        t = s->j0, s->j0 = s->j1, s->j1 = t;
        lambda = lambda / 3 > 1e-9 ? lambda / 3 : 1e-9;
      } else {
        lambda *= 4;
        if (step < s->accuracy) break; /* no decrease even for a negligible step: at the minimum */
      }
    }
    if (!accepted || step < s->accuracy) {
      *conv = 1;
      it++;
      break;
    }
  }
  *iters += it;
  return cost;
}

void ik_default_pose(const IkSolver *s, double *q) {
  double *x = s->xb;
  for (int k = 0; k < s->nf; k++)
    x[k] = clampd(s->m->coords[s->fidx[k]].default_value, s->lo[k], s->hi[k]);
  const double *in[2] = {x, s->qfix};
  double *o[2] = {s->r1, NULL};
  sx_func_eval(s->f, in, o, s->work);
  memcpy(q, s->r1 + 3 * s->nm, (size_t)s->n * sizeof *q);
}

/* Row weights and targets of a frame (markers present, coordinate tasks with a value); resets
 * info. Returns the markers present, *ntasks the coordinate tasks. */
static int frame_rows(IkSolver *s, const double *mk, const double *cref, IkFrameInfo *info, int *ntasks_out) {
  memset(info, 0, sizeof *info);
  info->max_marker = -1;
  int nm = s->nm;
  int present = 0;
  for (int i = 0; i < nm; i++) {
    int ok = s->mw[i] > 0 && isfinite(mk[3 * i]) && isfinite(mk[3 * i + 1]) && isfinite(mk[3 * i + 2]);
    present += ok;
    for (int a = 0; a < 3; a++) s->rw[3 * i + a] = ok ? s->mw[i] : 0, s->tg[3 * i + a] = ok ? mk[3 * i + a] : 0;
  }
  for (int c = 0; c < s->n; c++) s->rw[3 * nm + c] = 0, s->tg[3 * nm + c] = 0;
  int ntasks = 0;
  for (int j = 0; j < s->nct; j++) {
    int c = s->ct_coord[j];
    double v = s->ct_kind[j] == IK_VALUE_FROM_FILE ? (cref ? cref[c] : NAN) : s->ct_val[j];
    if (!isfinite(v) || !(s->ct_w[j] > 0)) continue;
    s->rw[3 * nm + c] = s->ct_w[j], s->tg[3 * nm + c] = v;
    ntasks++;
  }
  info->nmarkers = present;
  *ntasks_out = ntasks;
  return present;
}

/* Marker errors of the outputs in s->r0 against the frame's targets. */
static void frame_stats(IkSolver *s, IkFrameInfo *info) {
  double sq = 0, mx = -1;
  for (int i = 0; i < s->nm; i++) {
    if (!(s->rw[3 * i] > 0)) continue;
    double e2 = 0;
    for (int a = 0; a < 3; a++) {
      double e = s->r0[3 * i + a] - s->tg[3 * i + a];
      e2 += e * e;
    }
    sq += e2;
    if (sqrt(e2) > mx) mx = sqrt(e2), info->max_marker = i;
  }
  info->sq_error = sq;
  info->rms = info->nmarkers ? sqrt(sq / info->nmarkers) : 0;
  info->max = mx > 0 ? mx : 0;
}

void ik_frame_errors(IkSolver *s, const double *mk, const double *cref, const double *q, IkFrameInfo *info) {
  int ntasks;
  frame_rows(s, mk, cref, info, &ntasks);
  for (int k = 0; k < s->nf; k++) s->x[k] = q[s->fidx[k]];
  info->cost = evaluate(s, s->x, s->r0, s->j0);
  frame_stats(s, info);
}

void ik_marker_positions(IkSolver *s, const double *q, double *pos) {
  for (int k = 0; k < s->nf; k++) s->x[k] = q[s->fidx[k]];
  const double *in[2] = {s->x, s->qfix};
  double *o[2] = {s->r0, NULL};
  sx_func_eval(s->f, in, o, s->work);
  memcpy(pos, s->r0, 3 * (size_t)s->nm * sizeof *pos);
}

int ik_solve_frame(IkSolver *s, const double *mk, const double *cref, double *q, int cold, IkFrameInfo *info,
                   HlError *err) {
  IkFrameInfo dummy;
  if (!info) info = &dummy;
  int nf = s->nf, nm = s->nm, ntasks = 0;
  int present = frame_rows(s, mk, cref, info, &ntasks);
  /* starts */
  int nstart = cold ? 1 + (s->yaw >= 0 ? s->restarts : 0) : 1;
  double best = INFINITY;
  int best_conv = 0;
  for (int st = 0; st < nstart; st++) {
    if (cold) {
      for (int k = 0; k < nf; k++) s->x[k] = s->m->coords[s->fidx[k]].default_value;
      if (st > 0) s->x[s->yaw] += st * (2 * M_PI / nstart); /* turned by st/nstart of a turn */
    } else {
      for (int k = 0; k < nf; k++) s->x[k] = q[s->fidx[k]];
    }
    int conv = 0;
    double c = lm(s, &info->iterations, &conv);
    if (c < best) {
      best = c, best_conv = conv;
      memcpy(s->xb, s->x, (size_t)nf * sizeof *s->xb);
    }
  }
  if (!isfinite(best))
    return hl_error(err, HL_ERR_NUMERIC, "inverse kinematics: the model's marker positions are not finite");
  if (cold) /* a turned start may end a whole turn away: unbounded rotations within pi of their default */
    for (int k = 0; k < nf; k++) {
      const OsimCoordinate *C = &s->m->coords[s->fidx[k]];
      if (C->motion != OSIM_MOTION_ROTATIONAL || isfinite(s->lo[k]) || isfinite(s->hi[k])) continue;
      s->xb[k] -= 2 * M_PI * round((s->xb[k] - C->default_value) / (2 * M_PI));
    }
  /* the best start's outputs and its normal equations (to tell undetermined frames) */
  memcpy(s->x, s->xb, (size_t)nf * sizeof *s->x);
  info->cost = evaluate(s, s->x, s->r0, s->j0);
  normal_eq(s, s->r0, s->j0);
  memcpy(s->A, s->H, (size_t)nf * nf * sizeof *s->A);
  for (int k = 0; k < nf; k++) s->fixed[k] = 0;
  int rank_short = cholesky(nf, s->A, s->fixed, 1e-10);
  if (rank_short || 3 * present + ntasks < nf) info->status |= IK_FRAME_UNDETERMINED;
  if (!best_conv) info->status |= IK_FRAME_NOT_CONVERGED;
  memcpy(q, s->r0 + 3 * nm, (size_t)s->n * sizeof *q);
  frame_stats(s, info);
  return HL_OK;
}
