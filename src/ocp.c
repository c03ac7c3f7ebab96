/* ocp.c: optimal control problems on expression graphs, transcribed by Radau collocation. */
#include "hypoload/ocp.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ode.h"
#include "nlp_impl.h"

enum { DYN_NONE, DYN_EXPLICIT, DYN_IMPLICIT };

struct OcpProblem {
  SxGraph *g;
  int nx, nu, np, nd;
  Sx *x, *xdot, *u, *p, *d, *x0, *xf, t, tf, *s, h; /* symbols (s, h internal) */
  OcpSyms syms;
  char **x_names, **u_names;
  int dyn_kind;
  Sx *dyn; /* nx */
  /* path constraints, all blocks concatenated */
  int m_path;
  Sx *path;
  double *path_lb, *path_ub, *path_scale;
  char **path_names; /* m_path labels "name[i]" */
  int has_L, has_M;
  Sx L, M;
  OcpQuadrature quad;
  int m_bnd;
  Sx *bnd;
  double *bnd_lb, *bnd_ub;
  char **bnd_names;
  double t0, tf_val, tf_lb, tf_ub;
  int free_tf;
  double *xlb, *xub, *x0lb, *x0ub, *xflb, *xfub, *ulb, *uub, *plb, *pub;
  int scaling;
  double *xs_user, *us_user, *ps_user, obj_scale;
  char err[400];
  /* transcription */
  int N, deg;
  double tau[OCP_MAX_DEGREE + 1], C[(OCP_MAX_DEGREE + 1) * (OCP_MAX_DEGREE + 1)],
      B[OCP_MAX_DEGREE + 1];
  double *xs, *us, *ps, tfs; /* variable scale factors */
  double *po;                /* parameter offsets: p = ps p~ + po (affine scaling) */
  int p_affine;
  NlpProblem *nlp;
  NlpSxFn *f_coll, *f_mesh, *f_quad, *f_bnd;
  SxFunc *f_ode; /* explicit dynamics [x | u | p | d | t] -> f, for verification */
  int blk_coll, blk_mesh, blk_quad, blk_bnd, blk_cont;
  int *quad_j;   /* the points j used by the Radau quadrature block, n_quad_j */
  int n_quad_j;
  double *data;  /* (N*d+1) x nd */
  int *used_coll, *used_mesh, *used_quad; /* per point-function input: does it matter */
  double build_s;
};

/* Point-function input layout: [x | s | u | p | d | t | h]. */
static int IS(const OcpProblem *O) { return O->nx; }
static int IU(const OcpProblem *O) { return 2 * O->nx; }
static int IP(const OcpProblem *O) { return 2 * O->nx + O->nu; }
static int ID(const OcpProblem *O) { return 2 * O->nx + O->nu + O->np; }
static int IT(const OcpProblem *O) { return ID(O) + O->nd; }
static int NW(const OcpProblem *O) { return IT(O) + 2; }

static int fail(OcpProblem *O, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(O->err, sizeof O->err, fmt, ap);
  va_end(ap);
  return -1;
}

const char *ocp_error(const OcpProblem *O) { return O->err; }
const OcpSyms *ocp_sym(const OcpProblem *O) { return &O->syms; }
int ocp_nx(const OcpProblem *O) { return O->nx; }
int ocp_nu(const OcpProblem *O) { return O->nu; }
int ocp_np(const OcpProblem *O) { return O->np; }
int ocp_nd(const OcpProblem *O) { return O->nd; }
NlpProblem *ocp_nlp(OcpProblem *O) { return O->nlp; }
double ocp_build_seconds(const OcpProblem *O) { return O->build_s; }
int ocp_n_points(const OcpProblem *O) { return O->N * O->deg + 1; }

static char *dupstr(const char *s) {
  size_t n = strlen(s);
  char *d = hl_malloc(n + 1);
  if (d) memcpy(d, s, n + 1);
  return d;
}

static void free_names(char **v, int n) {
  if (!v) return;
  for (int i = 0; i < n; i++) hl_free(v[i]);
  hl_free(v);
}

/* Copies of names (or "prefix<i>" when names is NULL). */
static char **make_names(const char *const *names, const char *prefix, int n) {
  char **v = hl_calloc((size_t)n + 1, sizeof(char *));
  if (!v) return NULL;
  for (int i = 0; i < n; i++) {
    char buf[64];
    if (names && names[i]) snprintf(buf, sizeof buf, "%s", names[i]);
    else snprintf(buf, sizeof buf, "%s%d", prefix, i);
    v[i] = dupstr(buf);
    if (!v[i]) {
      free_names(v, n);
      return NULL;
    }
  }
  return v;
}

static double *filled(int n, double v) {
  double *a = hl_malloc(sizeof(double) * ((size_t)n + 1));
  if (a)
    for (int i = 0; i < n; i++) a[i] = v;
  return a;
}

OcpProblem *ocp_free(OcpProblem *O) {
  if (!O) return NULL;
  free_names(O->x_names, O->nx);
  free_names(O->u_names, O->nu);
  free_names(O->path_names, O->m_path);
  free_names(O->bnd_names, O->m_bnd);
  nlp_free(O->nlp);
  nlp_sxfn_free(O->f_coll);
  nlp_sxfn_free(O->f_mesh);
  nlp_sxfn_free(O->f_quad);
  nlp_sxfn_free(O->f_bnd);
  sx_func_free(O->f_ode);
  void *p[] = {O->x, O->xdot, O->u, O->p, O->d, O->x0, O->xf, O->s, O->dyn, O->path,
               O->path_lb, O->path_ub, O->path_scale, O->bnd, O->bnd_lb, O->bnd_ub, O->xlb,
               O->xub, O->x0lb, O->x0ub, O->xflb, O->xfub, O->ulb, O->uub, O->plb, O->pub,
               O->xs_user, O->us_user, O->ps_user, O->xs, O->us, O->ps, O->po, O->data, O->quad_j,
               O->used_coll, O->used_mesh, O->used_quad};
  for (size_t i = 0; i < sizeof p / sizeof p[0]; i++) hl_free(p[i]);
  hl_free(O);
  return NULL;
}

OcpProblem *ocp_new(SxGraph *g, int nx, int nu, int np, int nd, const char *const *x_names,
                    const char *const *u_names, char *err, size_t errlen) {
  if (!g || nx < 1 || nu < 0 || np < 0 || nd < 0) {
    snprintf(err, errlen, "ocp: invalid sizes (expected a graph, nx >= 1, nu, np, nd >= 0)");
    return NULL;
  }
  OcpProblem *O = hl_calloc(1, sizeof *O);
  if (!O) goto oom;
  O->g = g;
  O->nx = nx;
  O->nu = nu;
  O->np = np;
  O->nd = nd;
  O->x = hl_malloc(sizeof(Sx) * (size_t)nx);
  O->xdot = hl_malloc(sizeof(Sx) * (size_t)nx);
  O->s = hl_malloc(sizeof(Sx) * (size_t)nx);
  O->x0 = hl_malloc(sizeof(Sx) * (size_t)nx);
  O->xf = hl_malloc(sizeof(Sx) * (size_t)nx);
  O->u = hl_malloc(sizeof(Sx) * ((size_t)nu + 1));
  O->p = hl_malloc(sizeof(Sx) * ((size_t)np + 1));
  O->d = hl_malloc(sizeof(Sx) * ((size_t)nd + 1));
  O->x_names = make_names(x_names, "x", nx);
  O->u_names = make_names(u_names, "u", nu);
  O->xlb = filled(nx, -NLP_INF);
  O->xub = filled(nx, NLP_INF);
  O->x0lb = filled(nx, -NLP_INF);
  O->x0ub = filled(nx, NLP_INF);
  O->xflb = filled(nx, -NLP_INF);
  O->xfub = filled(nx, NLP_INF);
  O->ulb = filled(nu, -NLP_INF);
  O->uub = filled(nu, NLP_INF);
  O->plb = filled(np, -NLP_INF);
  O->pub = filled(np, NLP_INF);
  if (!O->x || !O->xdot || !O->s || !O->x0 || !O->xf || !O->u || !O->p || !O->d ||
      !O->x_names || !O->u_names || !O->xlb || !O->xub || !O->x0lb || !O->x0ub || !O->xflb ||
      !O->xfub || !O->ulb || !O->uub || !O->plb || !O->pub)
    goto oom;
  for (int i = 0; i < nx; i++) {
    char b[96];
    O->x[i] = sx_sym(g, O->x_names[i]);
    snprintf(b, sizeof b, "%s_dot", O->x_names[i]);
    O->xdot[i] = sx_sym(g, b);
    snprintf(b, sizeof b, "%s_0", O->x_names[i]);
    O->x0[i] = sx_sym(g, b);
    snprintf(b, sizeof b, "%s_f", O->x_names[i]);
    O->xf[i] = sx_sym(g, b);
    snprintf(b, sizeof b, "colsum_%s", O->x_names[i]);
    O->s[i] = sx_sym(g, b);
  }
  for (int i = 0; i < nu; i++) O->u[i] = sx_sym(g, O->u_names[i]);
  sx_sym_vec(g, "p", (uint32_t)np, O->p);
  sx_sym_vec(g, "d", (uint32_t)nd, O->d);
  O->t = sx_sym(g, "t");
  O->tf = sx_sym(g, "tf");
  O->h = sx_sym(g, "h");
  if (sx_graph_status(g)) {
    snprintf(err, errlen, "ocp: cannot make symbols: %s", sx_graph_error(g));
    return ocp_free(O);
  }
  O->syms = (OcpSyms){O->x, O->xdot, O->u, O->p, O->d, O->t, O->x0, O->xf, O->tf};
  O->t0 = 0;
  O->tf_val = 1;
  O->scaling = 1;
  O->obj_scale = 1;
  O->quad = OCP_QUAD_RADAU;
  return O;
oom:
  snprintf(err, errlen, "ocp: out of memory");
  return ocp_free(O);
}

/* ---- definition ------------------------------------------------------------------------------ */

static int set_dyn(OcpProblem *O, const Sx *f, int kind) {
  if (!f) return fail(O, "ocp: dynamics: expected %d expressions", O->nx);
  hl_free(O->dyn);
  O->dyn = hl_malloc(sizeof(Sx) * (size_t)O->nx);
  if (!O->dyn) return fail(O, "ocp: out of memory");
  for (int i = 0; i < O->nx; i++) {
    if (!sx_valid(f[i])) return fail(O, "ocp: dynamics expression %d is invalid", i);
    O->dyn[i] = f[i];
  }
  O->dyn_kind = kind;
  return 0;
}
int ocp_set_dynamics_explicit(OcpProblem *O, const Sx *f) { return set_dyn(O, f, DYN_EXPLICIT); }
int ocp_set_dynamics_implicit(OcpProblem *O, const Sx *F) { return set_dyn(O, F, DYN_IMPLICIT); }

/* Appends m entries to a growing array (element size sz). */
static int append(void *arr, int old, int m, const void *src, size_t sz) {
  void *q = hl_realloc(*(void **)arr, sz * (size_t)(old + m + 1));
  if (!q) return -1;
  *(void **)arr = q;
  memcpy((char *)q + sz * (size_t)old, src, sz * (size_t)m);
  return 0;
}

static int add_names(char ***names, int old, int m, const char *name) {
  char **q = hl_realloc(*names, sizeof(char *) * (size_t)(old + m + 1));
  if (!q) return -1;
  *names = q;
  for (int i = 0; i < m; i++) {
    char b[96];
    snprintf(b, sizeof b, "%s[%d]", name ? name : "path", i);
    q[old + i] = dupstr(b);
    if (!q[old + i]) return -1;
  }
  return 0;
}

int ocp_add_path(OcpProblem *O, int m, const Sx *g, const double *lb, const double *ub,
                 const double *scale, const char *name) {
  if (m < 1 || !g) return fail(O, "ocp: path constraint '%s': expected m >= 1 expressions",
                               name ? name : "");
  double *l = filled(m, 0), *u = filled(m, 0), *s = filled(m, 1);
  if (!l || !u || !s) {
    hl_free(l);
    hl_free(u);
    hl_free(s);
    return fail(O, "ocp: out of memory");
  }
  for (int i = 0; i < m; i++) {
    if (lb) l[i] = lb[i];
    if (ub) u[i] = ub[i];
    if (scale) s[i] = scale[i];
    if (!sx_valid(g[i]) || !(l[i] <= u[i]) || !(s[i] > 0)) {
      hl_free(l);
      hl_free(u);
      hl_free(s);
      return fail(O, "ocp: path constraint '%s'[%d]: expected a valid expression, lb <= ub and "
                     "a positive scale", name ? name : "", i);
    }
  }
  int old = O->m_path;
  int rc = append(&O->path, old, m, g, sizeof(Sx)) || append(&O->path_lb, old, m, l, sizeof(double)) ||
           append(&O->path_ub, old, m, u, sizeof(double)) ||
           append(&O->path_scale, old, m, s, sizeof(double)) ||
           add_names(&O->path_names, old, m, name);
  hl_free(l);
  hl_free(u);
  hl_free(s);
  if (rc) return fail(O, "ocp: out of memory");
  O->m_path += m;
  return 0;
}

int ocp_set_lagrange(OcpProblem *O, Sx L, OcpQuadrature q) {
  if (!sx_valid(L)) return fail(O, "ocp: Lagrange cost: invalid expression");
  O->L = L;
  O->has_L = 1;
  O->quad = q;
  return 0;
}

int ocp_set_mayer(OcpProblem *O, Sx M) {
  if (!sx_valid(M)) return fail(O, "ocp: Mayer cost: invalid expression");
  O->M = M;
  O->has_M = 1;
  return 0;
}

int ocp_add_boundary(OcpProblem *O, int m, const Sx *e, const double *lb, const double *ub,
                     const char *name) {
  if (m < 1 || !e) return fail(O, "ocp: boundary constraint: expected m >= 1 expressions");
  int old = O->m_bnd;
  for (int i = 0; i < m; i++)
    if (!sx_valid(e[i]) || (lb && ub && !(lb[i] <= ub[i])))
      return fail(O, "ocp: boundary constraint '%s'[%d]: expected a valid expression and lb <= ub",
                  name ? name : "", i);
  double *l = filled(m, 0), *u = filled(m, 0);
  if (!l || !u) {
    hl_free(l);
    hl_free(u);
    return fail(O, "ocp: out of memory");
  }
  for (int i = 0; i < m; i++) {
    if (lb) l[i] = lb[i];
    if (ub) u[i] = ub[i];
  }
  int rc = append(&O->bnd, old, m, e, sizeof(Sx)) || append(&O->bnd_lb, old, m, l, sizeof(double)) ||
           append(&O->bnd_ub, old, m, u, sizeof(double)) ||
           add_names(&O->bnd_names, old, m, name ? name : "boundary");
  hl_free(l);
  hl_free(u);
  if (rc) return fail(O, "ocp: out of memory");
  O->m_bnd += m;
  return 0;
}

int ocp_set_time(OcpProblem *O, double t0, double tf) {
  if (!isfinite(t0) || !isfinite(tf) || !(tf > t0))
    return fail(O, "ocp: time horizon: expected finite t0 < tf, got [%g, %g]", t0, tf);
  O->t0 = t0;
  O->tf_val = tf;
  O->free_tf = 0;
  return 0;
}

int ocp_set_free_time(OcpProblem *O, double t0, double tf_guess, double lb, double ub) {
  if (!isfinite(t0) || !(lb > t0) || !(ub >= lb) || !isfinite(ub) || !(tf_guess > t0))
    return fail(O, "ocp: free final time: expected t0 < tf_lb <= tf_ub (finite) and a guess "
                   "after t0");
  O->t0 = t0;
  O->tf_val = tf_guess;
  O->tf_lb = lb;
  O->tf_ub = ub;
  O->free_tf = 1;
  return 0;
}

static int set_bounds(OcpProblem *O, int n, double *dl, double *du, const double *lb,
                      const double *ub, const char *what) {
  for (int i = 0; i < n; i++) {
    double l = lb ? lb[i] : -NLP_INF, u = ub ? ub[i] : NLP_INF;
    if (isnan(l) || isnan(u) || l > u) return fail(O, "ocp: %s bounds [%d]: lb > ub", what, i);
    dl[i] = l <= -NLP_INF ? -NLP_INF : l;
    du[i] = u >= NLP_INF ? NLP_INF : u;
  }
  return 0;
}
int ocp_bound_x(OcpProblem *O, const double *lb, const double *ub) {
  return set_bounds(O, O->nx, O->xlb, O->xub, lb, ub, "state");
}
int ocp_bound_x0(OcpProblem *O, const double *lb, const double *ub) {
  return set_bounds(O, O->nx, O->x0lb, O->x0ub, lb, ub, "initial state");
}
int ocp_bound_xf(OcpProblem *O, const double *lb, const double *ub) {
  return set_bounds(O, O->nx, O->xflb, O->xfub, lb, ub, "final state");
}
int ocp_bound_u(OcpProblem *O, const double *lb, const double *ub) {
  return set_bounds(O, O->nu, O->ulb, O->uub, lb, ub, "control");
}
int ocp_bound_p(OcpProblem *O, const double *lb, const double *ub) {
  return set_bounds(O, O->np, O->plb, O->pub, lb, ub, "parameter");
}

static int copy_opt(double **dst, const double *src, int n) {
  hl_free(*dst);
  *dst = NULL;
  if (!src) return 0;
  *dst = hl_malloc(sizeof(double) * ((size_t)n + 1));
  if (!*dst) return -1;
  memcpy(*dst, src, sizeof(double) * (size_t)n);
  return 0;
}

int ocp_set_param_affine(OcpProblem *O, int on) {
  O->p_affine = on;
  return 0;
}

int ocp_set_scaling(OcpProblem *O, int on, const double *xs, const double *us, const double *ps,
                    double obj_scale) {
  if (!(obj_scale > 0)) return fail(O, "ocp: objective scale must be positive");
  const double *arrs[3] = {xs, us, ps};
  int ns[3] = {O->nx, O->nu, O->np};
  for (int a = 0; a < 3; a++)
    for (int i = 0; arrs[a] && i < ns[a]; i++)
      if (!(arrs[a][i] > 0) || !isfinite(arrs[a][i]))
        return fail(O, "ocp: scale factors must be positive and finite");
  O->scaling = on;
  O->obj_scale = obj_scale;
  if (copy_opt(&O->xs_user, xs, O->nx) || copy_opt(&O->us_user, us, O->nu) ||
      copy_opt(&O->ps_user, ps, O->np))
    return fail(O, "ocp: out of memory");
  return 0;
}

/* ---- transcription --------------------------------------------------------------------------- */

/* s = max(|lb|, |ub|) over the finite bounds; 1 when unbounded or zero. */
static double bound_scale(double lb, double ub) {
  double s = 0;
  if (lb > -NLP_INF) s = fabs(lb);
  if (ub < NLP_INF && fabs(ub) > s) s = fabs(ub);
  return s > 0 ? s : 1;
}

static int n_vars(const OcpProblem *O) {
  return O->nx + O->N * (O->nu + (O->deg + 1) * O->nx) + O->np + (O->free_tf ? 1 : 0);
}
/* Index of state variable block X_{k,j}: j = 0 is the mesh point k (k = 0..N), j = 1..d the
 * collocation points of interval k. */
static int xvar(const OcpProblem *O, int k, int j) {
  int per = O->nu + (O->deg + 1) * O->nx;
  if (j == 0) return k == 0 ? 0 : O->nx + (k - 1) * per + O->nu + O->deg * O->nx;
  return O->nx + k * per + O->nu + (j - 1) * O->nx;
}
static int uvar(const OcpProblem *O, int k) {
  return O->nx + k * (O->nu + (O->deg + 1) * O->nx);
}
int ocp_control_index(const OcpProblem *O, int k, int i) {
  return O->nlp && k >= 0 && k < O->N && i >= 0 && i < O->nu ? uvar(O, k) + i : -1;
}
double ocp_control_scale(const OcpProblem *O, int i) {
  return O->nlp && i >= 0 && i < O->nu ? O->us[i] : 0;
}
static int pvar(const OcpProblem *O) { return O->nx + O->N * (O->nu + (O->deg + 1) * O->nx); }
static int tfvar(const OcpProblem *O) { return pvar(O) + O->np; }
static int rows_per_interval(const OcpProblem *O) {
  return O->m_path + (O->deg + 1) * O->nx;
}

double ocp_point_time(const OcpProblem *O, int i) {
  int d = O->deg > 0 ? O->deg : 1;
  int k = i / d, j = i % d;
  double h = (O->tf_val - O->t0) / (O->N > 0 ? O->N : 1);
  return O->t0 + (k + O->tau[j]) * h;
}

/* Input map of a point function at (k, j) into the caller's buffers; used[c] says whether
 * input c matters (inputs without a Jacobian column get no terms). */
static int build_map(const OcpProblem *O, int k, int j, const int *used, NlpInMap *map,
                     double **pb, int **pptr, int **pvar_, double **pcoef) {
  int nw = NW(O), d = O->deg, n1 = d + 1;
  double *b = *pb;
  int *ptr = *pptr, *var = *pvar_;
  double *coef = *pcoef;
  int a = 0;
  int point = k * d + j;
  double h = (O->tf_val - O->t0) / O->N;
  double c_t = (k + O->tau[j]) / O->N;
  for (int c = 0; c < nw; c++) {
    ptr[c] = a;
    b[c] = 0;
    if (!used[c]) continue;
    if (c < IS(O)) { /* x */
      var[a] = xvar(O, k, j) + c;
      coef[a++] = O->xs[c];
    } else if (c < IU(O)) { /* s = sum_r C[r][j] X_{k,r} */
      int i = c - IS(O);
      for (int r = 0; r < n1; r++) {
        double cr = O->C[r * n1 + j];
        if (cr == 0) continue;
        var[a] = xvar(O, k, r) + i;
        coef[a++] = cr * O->xs[i];
      }
    } else if (c < IP(O)) {
      int i = c - IU(O);
      var[a] = uvar(O, k < O->N ? k : O->N - 1) + i;
      coef[a++] = O->us[i];
    } else if (c < ID(O)) {
      int i = c - IP(O);
      var[a] = pvar(O) + i;
      coef[a++] = O->ps[i];
      b[c] = O->po[i];
    } else if (c < IT(O)) {
      b[c] = O->data[(size_t)point * O->nd + (c - ID(O))];
    } else if (c == IT(O)) { /* t = t0 + c_t (tf - t0) */
      if (O->free_tf) {
        b[c] = O->t0 * (1 - c_t);
        var[a] = tfvar(O);
        coef[a++] = c_t * O->tfs;
      } else {
        b[c] = O->t0 + (k + O->tau[j]) * h;
      }
    } else { /* h = (tf - t0) / N */
      if (O->free_tf) {
        b[c] = -O->t0 / O->N;
        var[a] = tfvar(O);
        coef[a++] = O->tfs / O->N;
      } else {
        b[c] = h;
      }
    }
  }
  ptr[nw] = a;
  map->b = b;
  map->ptr = ptr;
  map->var = var;
  map->coef = coef;
  return 0;
}

/* used[c] = 1 when column c of the function's Jacobian has an entry. */
static int *used_inputs(const NlpFn *f) {
  int *u = hl_calloc((size_t)f->n_in + 1, sizeof(int));
  if (!u) return NULL;
  for (int e = 0; e < f->jac_nnz; e++) u[f->jac_col[e]] = 1;
  return u;
}

/* Continuity X_{k+1,0} - X_{k,d}: linear, inputs [a | b], out = a - b. */
typedef struct {
  int nx;
  int *jr, *jc;
} ContCtx;
static int cont_eval(void *ctx, const double *w, double *o) {
  const ContCtx *c = ctx;
  for (int i = 0; i < c->nx; i++) o[i] = w[i] - w[c->nx + i];
  return 0;
}
static int cont_jac(void *ctx, const double *w, double *jv) {
  const ContCtx *c = ctx;
  for (int i = 0; i < c->nx; i++) {
    jv[2 * i] = 1;
    jv[2 * i + 1] = -1;
  }
  return 0;
}
static void cont_free(void *p) {
  ContCtx *c = p;
  hl_free(c->jr);
  hl_free(c->jc);
  hl_free(c);
}

/* Builds the point functions on the graph: collocation residual, mesh function (path
 * constraints and mesh-point cost), Radau-quadrature cost, end-point function. */
static int build_functions(OcpProblem *O) {
  int nx = O->nx, nw = NW(O);
  char err[300];
  Sx *w = hl_malloc(sizeof(Sx) * (size_t)nw);
  Sx *xdv = hl_malloc(sizeof(Sx) * (size_t)nx);
  Sx *res = hl_malloc(sizeof(Sx) * (size_t)(nx + O->m_path + 2));
  Sx *ep = hl_malloc(sizeof(Sx) * (size_t)(2 * nx + O->np + 1));
  Sx *eo = hl_malloc(sizeof(Sx) * (size_t)(O->m_bnd + 2));
  const char **names = hl_malloc(sizeof(char *) * (size_t)(nx + O->m_path + O->m_bnd + 2));
  int rc = -1;
  if (!w || !xdv || !res || !ep || !eo || !names) {
    fail(O, "ocp: out of memory");
    goto done;
  }
  for (int i = 0; i < nx; i++) {
    w[i] = O->x[i];
    w[IS(O) + i] = O->s[i];
    xdv[i] = sx_div(O->s[i], O->h); /* xdot = sum_r C[r][j] X_r / h */
  }
  for (int i = 0; i < O->nu; i++) w[IU(O) + i] = O->u[i];
  for (int i = 0; i < O->np; i++) w[IP(O) + i] = O->p[i];
  for (int i = 0; i < O->nd; i++) w[ID(O) + i] = O->d[i];
  w[IT(O)] = O->t;
  w[IT(O) + 1] = O->h;
  /* collocation residual */
  if (O->dyn_kind == DYN_EXPLICIT) {
    for (int i = 0; i < nx; i++) res[i] = sx_sub(sx_mul(O->h, O->dyn[i]), O->s[i]);
  } else {
    if (sx_substitute((uint32_t)nx, O->dyn, (uint32_t)nx, O->xdot, xdv, res)) {
      fail(O, "ocp: substituting the state derivative failed: %s", sx_graph_error(O->g));
      goto done;
    }
  }
  for (int i = 0; i < nx; i++) names[i] = O->x_names[i];
  O->f_coll = nlp_sxfn_new("collocation", (uint32_t)nw, w, (uint32_t)nx, res, 1, names, err,
                           sizeof err);
  if (!O->f_coll) {
    fail(O, "ocp: dynamics: %s", err);
    goto done;
  }
  /* mesh function: path constraints (xdot substituted) and h*L when the quadrature is MESH */
  int nm = 0;
  if (O->m_path > 0) {
    if (sx_substitute((uint32_t)O->m_path, O->path, (uint32_t)nx, O->xdot, xdv, res)) {
      fail(O, "ocp: substituting the state derivative failed: %s", sx_graph_error(O->g));
      goto done;
    }
    for (int i = 0; i < O->m_path; i++) names[i] = O->path_names[i];
    nm = O->m_path;
  }
  Sx hL = {0};
  if (O->has_L) {
    Sx Ls;
    if (sx_substitute(1, &O->L, (uint32_t)nx, O->xdot, xdv, &Ls)) {
      fail(O, "ocp: substituting the state derivative failed: %s", sx_graph_error(O->g));
      goto done;
    }
    hL = sx_mul(O->h, Ls);
  }
  if (O->has_L && O->quad == OCP_QUAD_MESH) {
    res[nm] = hL;
    names[nm++] = "lagrange";
  }
  if (nm > 0) {
    O->f_mesh = nlp_sxfn_new("mesh", (uint32_t)nw, w, (uint32_t)nm, res, 1, names, err,
                             sizeof err);
    if (!O->f_mesh) {
      fail(O, "ocp: path constraints: %s", err);
      goto done;
    }
  }
  if (O->has_L && O->quad == OCP_QUAD_RADAU) {
    names[0] = "lagrange";
    O->f_quad = nlp_sxfn_new("quadrature", (uint32_t)nw, w, 1, &hL, 1, names, err, sizeof err);
    if (!O->f_quad) {
      fail(O, "ocp: Lagrange cost: %s", err);
      goto done;
    }
  }
  /* end-point function [x0 | xf | p | tf] -> [M | e] */
  int ne = 0;
  if (O->has_M) {
    eo[ne] = O->M;
    names[ne++] = "mayer";
  }
  for (int i = 0; i < O->m_bnd; i++) {
    eo[ne] = O->bnd[i];
    names[ne++] = O->bnd_names[i];
  }
  if (ne > 0) {
    for (int i = 0; i < nx; i++) {
      ep[i] = O->x0[i];
      ep[nx + i] = O->xf[i];
    }
    for (int i = 0; i < O->np; i++) ep[2 * nx + i] = O->p[i];
    ep[2 * nx + O->np] = O->tf;
    O->f_bnd = nlp_sxfn_new("endpoint", (uint32_t)(2 * nx + O->np + 1), ep, (uint32_t)ne, eo, 1,
                            names, err, sizeof err);
    if (!O->f_bnd) {
      fail(O, "ocp: end-point terms: %s", err);
      goto done;
    }
  }
  /* explicit dynamics as a plain function for forward simulation */
  if (O->dyn_kind == DYN_EXPLICIT) {
    SxVec in[5] = {{"x", (uint32_t)nx, O->x}, {"u", (uint32_t)O->nu, O->u},
                   {"p", (uint32_t)O->np, O->p}, {"d", (uint32_t)O->nd, O->d},
                   {"t", 1, &O->t}};
    SxVec out = {"f", (uint32_t)nx, O->dyn};
    SxErr se = {0};
    O->f_ode = sx_func_new("ode", 5, in, 1, &out, &se);
    if (!O->f_ode) {
      fail(O, "ocp: explicit dynamics: %s", se.msg);
      goto done;
    }
  }
  rc = 0;
done:
  hl_free(w);
  hl_free(xdv);
  hl_free(res);
  hl_free(ep);
  hl_free(eo);
  hl_free(names);
  return rc;
}

int ocp_transcribe(OcpProblem *O, int N, int d) {
  double t_start = nlp_now();
  if (O->nlp) return fail(O, "ocp: already transcribed");
  if (N < 1 || d < 1 || d > OCP_MAX_DEGREE)
    return fail(O, "ocp: mesh: expected N >= 1 intervals and degree 1..%d, got N = %d, d = %d",
                OCP_MAX_DEGREE, N, d);
  if (O->dyn_kind == DYN_NONE) return fail(O, "ocp: no dynamics set");
  if (!O->has_L && !O->has_M) return fail(O, "ocp: no cost (Lagrange or Mayer) set");
  O->N = N;
  O->deg = d;
  ocp_radau(d, O->tau, O->C, NULL, O->B);
  int nx = O->nx, nu = O->nu, np = O->np, n1 = d + 1;
  /* scale factors */
  O->xs = filled(nx, 1);
  O->us = filled(nu, 1);
  O->ps = filled(np, 1);
  O->po = filled(np, 0);
  O->data = hl_calloc((size_t)(N * d + 1) * (size_t)O->nd + 1, sizeof(double));
  if (!O->xs || !O->us || !O->ps || !O->po || !O->data) return fail(O, "ocp: out of memory");
  O->tfs = 1;
  if (O->scaling) {
    for (int i = 0; i < nx; i++)
      O->xs[i] = O->xs_user ? O->xs_user[i] : bound_scale(O->xlb[i], O->xub[i]);
    for (int i = 0; i < nu; i++)
      O->us[i] = O->us_user ? O->us_user[i] : bound_scale(O->ulb[i], O->uub[i]);
    for (int i = 0; i < np; i++) {
      O->ps[i] = O->ps_user ? O->ps_user[i] : bound_scale(O->plb[i], O->pub[i]);
      /* FORMULATION.md 6.6: static parameters with finite bounds map onto [-0.5, 0.5] */
      if (O->p_affine && O->plb[i] > -NLP_INF && O->pub[i] < NLP_INF && O->pub[i] > O->plb[i]) {
        O->ps[i] = O->pub[i] - O->plb[i];
        O->po[i] = 0.5 * (O->pub[i] + O->plb[i]);
      }
    }
    if (O->free_tf) O->tfs = bound_scale(O->tf_lb, O->tf_ub);
  }
  if (build_functions(O)) return -1;
  int n = n_vars(O);
  int m = N * rows_per_interval(O) + O->m_bnd;
  O->nlp = nlp_new(n, m);
  if (!O->nlp) return fail(O, "ocp: out of memory");
  NlpProblem *P = O->nlp;
  /* variable bounds (scaled) and names */
  double *zl = nlp_zl(P), *zu = nlp_zu(P);
#define SETB(idx, lo, hi, s)                                   \
  do {                                                         \
    zl[idx] = (lo) <= -NLP_INF ? -NLP_INF : (lo) / (s);        \
    zu[idx] = (hi) >= NLP_INF ? NLP_INF : (hi) / (s);          \
  } while (0)
  for (int k = 0; k <= N; k++)
    for (int j = 0; j < (k < N ? n1 : 1); j++) {
      int v = xvar(O, k, j);
      for (int i = 0; i < nx; i++) {
        double lo = O->xlb[i], hi = O->xub[i];
        if (k == 0 && j == 0) {
          lo = O->x0lb[i] > -NLP_INF ? O->x0lb[i] : lo;
          hi = O->x0ub[i] < NLP_INF ? O->x0ub[i] : hi;
        }
        if (k == N) {
          lo = O->xflb[i] > -NLP_INF ? O->xflb[i] : lo;
          hi = O->xfub[i] < NLP_INF ? O->xfub[i] : hi;
        }
        SETB(v + i, lo, hi, O->xs[i]);
      }
    }
  for (int k = 0; k < N; k++)
    for (int i = 0; i < nu; i++) SETB(uvar(O, k) + i, O->ulb[i], O->uub[i], O->us[i]);
  for (int i = 0; i < np; i++)
    SETB(pvar(O) + i, O->plb[i] - O->po[i], O->pub[i] - O->po[i], O->ps[i]);
  if (O->free_tf) SETB(tfvar(O), O->tf_lb, O->tf_ub, O->tfs);
#undef SETB
  /* row bounds */
  double *gl = nlp_gl(P), *gu = nlp_gu(P);
  int rpi = rows_per_interval(O);
  for (int k = 0; k < N; k++)
    for (int i = 0; i < O->m_path; i++) {
      double s = O->path_scale[i];
      gl[k * rpi + i] = O->path_lb[i] <= -NLP_INF ? -NLP_INF : O->path_lb[i] / s;
      gu[k * rpi + i] = O->path_ub[i] >= NLP_INF ? NLP_INF : O->path_ub[i] / s;
    }
  for (int i = 0; i < O->m_bnd; i++) {
    gl[N * rpi + i] = O->bnd_lb[i];
    gu[N * rpi + i] = O->bnd_ub[i];
  }
  /* blocks */
  int *rows = hl_malloc(sizeof(int) * (size_t)(nx + O->m_path + O->m_bnd + 2));
  double *scl = hl_malloc(sizeof(double) * (size_t)(nx + O->m_path + O->m_bnd + 2));
  int nw = NW(O);
  size_t cap = (size_t)nx * (size_t)(n1 + 1) + (size_t)nu + (size_t)np + 4;
  double *mb = hl_malloc(sizeof(double) * (size_t)(nw + 2 * nx + np + 2));
  int *mptr = hl_malloc(sizeof(int) * (size_t)(nw + 2 * nx + np + 3));
  int *mvar = hl_malloc(sizeof(int) * (cap + 2 * (size_t)nx + (size_t)np + 2));
  double *mcoef = hl_malloc(sizeof(double) * (cap + 2 * (size_t)nx + (size_t)np + 2));
  ContCtx *cc = hl_calloc(1, sizeof *cc);
  int rc = -1;
  if (!rows || !scl || !mb || !mptr || !mvar || !mcoef || !cc) {
    hl_free(cc);
    fail(O, "ocp: out of memory");
    goto done;
  }
  cc->nx = nx;
  cc->jr = hl_malloc(sizeof(int) * (size_t)(2 * nx));
  cc->jc = hl_malloc(sizeof(int) * (size_t)(2 * nx));
  if (!cc->jr || !cc->jc || nlp_own(P, cc, cont_free)) {
    cont_free(cc);
    fail(O, "ocp: out of memory");
    goto done;
  }
  for (int i = 0; i < nx; i++) {
    cc->jr[2 * i] = cc->jr[2 * i + 1] = i;
    cc->jc[2 * i] = i;
    cc->jc[2 * i + 1] = nx + i;
  }
  NlpFn cont = {2 * nx, nx, 2 * nx, cc->jr, cc->jc, 0, NULL, NULL, cont_eval, cont_jac, NULL,
                cc, (const char *const *)O->x_names};
  /* collocation block */
  for (int i = 0; i < nx; i++) {
    rows[i] = i;
    scl[i] = 1 / O->xs[i];
  }
  O->blk_coll = nlp_add_block(P, nlp_sxfn(O->f_coll), rows, scl, "collocation");
  O->blk_cont = nlp_add_block(P, &cont, rows, scl, "continuity");
  O->blk_mesh = O->blk_quad = O->blk_bnd = -1;
  if (O->f_mesh) {
    int nm = nlp_sxfn(O->f_mesh)->n_out;
    for (int i = 0; i < O->m_path; i++) {
      rows[i] = i;
      scl[i] = 1 / O->path_scale[i];
    }
    if (nm > O->m_path) {
      rows[O->m_path] = NLP_ROW_OBJ;
      scl[O->m_path] = 1;
    }
    O->blk_mesh = nlp_add_block(P, nlp_sxfn(O->f_mesh), rows, scl, "path");
  }
  if (O->f_quad) {
    rows[0] = NLP_ROW_OBJ;
    scl[0] = 1;
    O->blk_quad = nlp_add_block(P, nlp_sxfn(O->f_quad), rows, scl, "lagrange");
  }
  if (O->f_bnd) {
    int ne = 0;
    if (O->has_M) {
      rows[ne] = NLP_ROW_OBJ;
      scl[ne++] = 1;
    }
    for (int i = 0; i < O->m_bnd; i++) {
      rows[ne] = i;
      scl[ne++] = 1;
    }
    O->blk_bnd = nlp_add_block(P, nlp_sxfn(O->f_bnd), rows, scl, "boundary");
  }
  if (O->blk_coll < 0 || O->blk_cont < 0 || (O->f_mesh && O->blk_mesh < 0) ||
      (O->f_quad && O->blk_quad < 0) || (O->f_bnd && O->blk_bnd < 0)) {
    fail(O, "ocp: could not add blocks");
    goto done;
  }
  O->used_coll = used_inputs(nlp_sxfn(O->f_coll));
  if (O->f_mesh) O->used_mesh = used_inputs(nlp_sxfn(O->f_mesh));
  if (O->f_quad) O->used_quad = used_inputs(nlp_sxfn(O->f_quad));
  O->quad_j = hl_malloc(sizeof(int) * (size_t)n1);
  if (!O->used_coll || (O->f_mesh && !O->used_mesh) || (O->f_quad && !O->used_quad) ||
      !O->quad_j) {
    fail(O, "ocp: out of memory");
    goto done;
  }
  for (int j = 0; j < n1; j++)
    if (fabs(O->B[j]) > 1e-14) O->quad_j[O->n_quad_j++] = j;
  double objw = 1 / O->obj_scale;
  NlpInMap map;
  /* instances in the order of the rows: per interval path, collocation, continuity */
  for (int k = 0; k < N; k++) {
    int r0 = k * rpi;
    if (O->f_mesh) {
      build_map(O, k, 0, O->used_mesh, &map, &mb, &mptr, &mvar, &mcoef);
      if (nlp_add_instance(P, O->blk_mesh, r0, objw, &map, k)) goto add_fail;
    }
    for (int j = 1; j <= d; j++) {
      build_map(O, k, j, O->used_coll, &map, &mb, &mptr, &mvar, &mcoef);
      if (nlp_add_instance(P, O->blk_coll, r0 + O->m_path + (j - 1) * nx, 1.0, &map, k))
        goto add_fail;
    }
    for (int i = 0; i < nx; i++) {
      mptr[i] = i;
      mvar[i] = xvar(O, k + 1, 0) + i;
      mcoef[i] = O->xs[i];
      mptr[nx + i] = nx + i;
      mvar[nx + i] = xvar(O, k, d) + i;
      mcoef[nx + i] = O->xs[i];
    }
    mptr[2 * nx] = 2 * nx;
    NlpInMap cm = {NULL, mptr, mvar, mcoef};
    if (nlp_add_instance(P, O->blk_cont, r0 + O->m_path + d * nx, 1.0, &cm, k)) goto add_fail;
    if (O->f_quad)
      for (int q = 0; q < O->n_quad_j; q++) {
        int j = O->quad_j[q];
        build_map(O, k, j, O->used_quad, &map, &mb, &mptr, &mvar, &mcoef);
        if (nlp_add_instance(P, O->blk_quad, 0, O->B[j] * objw, &map, k)) goto add_fail;
      }
  }
  if (O->f_bnd) {
    int a = 0, c = 0;
    for (int i = 0; i < nx; i++, c++) {
      mptr[c] = a;
      mvar[a] = xvar(O, 0, 0) + i;
      mcoef[a++] = O->xs[i];
    }
    for (int i = 0; i < nx; i++, c++) {
      mptr[c] = a;
      mvar[a] = xvar(O, N, 0) + i;
      mcoef[a++] = O->xs[i];
    }
    for (int i = 0; i < np; i++, c++) {
      mptr[c] = a;
      mvar[a] = pvar(O) + i;
      mcoef[a++] = O->ps[i];
    }
    mptr[c] = a;
    mb[c] = 0;
    for (int q = 0; q < c; q++) mb[q] = 0;
    for (int i = 0; i < np; i++) mb[2 * nx + i] = O->po[i];
    if (O->free_tf) {
      mvar[a] = tfvar(O);
      mcoef[a++] = O->tfs;
    } else {
      mb[c] = O->tf_val;
    }
    mptr[c + 1] = a;
    NlpInMap bm = {mb, mptr, mvar, mcoef};
    if (nlp_add_instance(P, O->blk_bnd, N * rpi, objw, &bm, -1)) goto add_fail;
  }
  /* names of variables for messages: "q0 at point 7" */
  char err[300];
  if (nlp_finalize(P, err, sizeof err)) {
    fail(O, "ocp: %s", err);
    goto done;
  }
  rc = 0;
  goto done;
add_fail:
  fail(O, "ocp: could not add an instance (out of memory)");
done:
  hl_free(rows);
  hl_free(scl);
  hl_free(mb);
  hl_free(mptr);
  hl_free(mvar);
  hl_free(mcoef);
  O->build_s = nlp_now() - t_start;
  return rc;
}

int ocp_codegen(OcpProblem *O, const SxCodegenOpts *opts) {
  if (!O->nlp) return fail(O, "ocp: code generation before ocp_transcribe");
  double t0 = nlp_now();
  NlpSxFn *fs[4] = {O->f_coll, O->f_mesh, O->f_quad, O->f_bnd};
  int worst = 0;
  char err[300];
  for (int i = 0; i < 4; i++) {
    if (!fs[i]) continue;
    int rc = nlp_sxfn_compile(fs[i], opts, err, sizeof err);
    if (rc < 0) {
      O->build_s += nlp_now() - t0;
      return fail(O, "ocp: %s", err);
    }
    if (rc > worst) worst = rc;
  }
  O->build_s += nlp_now() - t0;
  return worst;
}

int ocp_set_data(OcpProblem *O, int i, const double *dv) {
  if (!O->nlp) return fail(O, "ocp: set data after ocp_transcribe");
  int np_ = ocp_n_points(O);
  if (i < 0 || i >= np_) return fail(O, "ocp: data point %d out of range (0..%d)", i, np_ - 1);
  int d = O->deg;
  for (int c = 0; c < O->nd; c++) {
    if (!isfinite(dv[c])) return fail(O, "ocp: data at point %d, entry %d is not finite", i, c);
    O->data[(size_t)i * O->nd + c] = dv[c];
  }
  int k = i / d, j = i % d;
  /* every instance that evaluates at this point: (k, j), and (k-1, d) for a mesh point */
  for (int c = 0; c < O->nd; c++) {
    int col = ID(O) + c;
    double v = dv[c];
    if (k < O->N) {
      if (j == 0 && O->f_mesh && O->used_mesh[col]) nlp_set_instance_const(O->nlp, O->blk_mesh, k, col, v);
      if (j > 0 && O->used_coll[col])
        nlp_set_instance_const(O->nlp, O->blk_coll, k * d + (j - 1), col, v);
    }
    if (j == 0 && k > 0 && O->used_coll[col])
      nlp_set_instance_const(O->nlp, O->blk_coll, (k - 1) * d + (d - 1), col, v);
    if (O->f_quad && O->used_quad[col])
      for (int q = 0; q < O->n_quad_j; q++) {
        int jj = O->quad_j[q];
        if (k < O->N && jj == j)
          nlp_set_instance_const(O->nlp, O->blk_quad, k * O->n_quad_j + q, col, v);
        if (j == 0 && k > 0 && jj == d)
          nlp_set_instance_const(O->nlp, O->blk_quad, (k - 1) * O->n_quad_j + q, col, v);
      }
  }
  return 0;
}

/* ---- guesses --------------------------------------------------------------------------------- */

static void interp_row(int nt, const double *t, const double *v, int nv, int stride, double tq,
                       double *out) {
  if (nt == 1 || tq <= t[0]) {
    for (int i = 0; i < nv; i++) out[i] = v[i];
    return;
  }
  if (tq >= t[nt - 1]) {
    for (int i = 0; i < nv; i++) out[i] = v[(size_t)(nt - 1) * stride + i];
    return;
  }
  int lo = 0, hi = nt - 1;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (t[mid] <= tq) lo = mid;
    else hi = mid;
  }
  double a = (tq - t[lo]) / (t[hi] - t[lo]);
  for (int i = 0; i < nv; i++)
    out[i] = (1 - a) * v[(size_t)lo * stride + i] + a * v[(size_t)hi * stride + i];
}

static double clip0(double lo, double hi) { return 0 < lo ? lo : 0 > hi ? hi : 0; }

int ocp_guess(OcpProblem *O, int nt, const double *t, const double *x, const double *u,
              const double *p, double *z) {
  if (!O->nlp) return fail(O, "ocp: guess before ocp_transcribe");
  if ((x || u) && (nt < 1 || !t)) return fail(O, "ocp: guess: expected nt >= 1 times");
  for (int i = 1; (x || u) && i < nt; i++)
    if (!(t[i] > t[i - 1])) return fail(O, "ocp: guess: times must increase (at %d)", i);
  const double *zl = nlp_zl(O->nlp), *zu = nlp_zu(O->nlp);
  int nx = O->nx, d = O->deg;
  double xv[1024], uv[1024];
  if (nx > 1024 || O->nu > 1024) return fail(O, "ocp: guess: too many states or controls");
  double h = (O->tf_val - O->t0) / O->N;
  for (int k = 0; k <= O->N; k++)
    for (int j = 0; j < (k < O->N ? d + 1 : 1); j++) {
      int v = xvar(O, k, j);
      double tq = O->t0 + (k + O->tau[j]) * h;
      if (x) interp_row(nt, t, x, nx, nx, tq, xv);
      for (int i = 0; i < nx; i++)
        z[v + i] = x ? xv[i] / O->xs[i] : clip0(zl[v + i], zu[v + i]);
    }
  for (int k = 0; k < O->N; k++) {
    int v = uvar(O, k);
    if (u) interp_row(nt, t, u, O->nu, O->nu, O->t0 + k * h, uv);
    for (int i = 0; i < O->nu; i++) z[v + i] = u ? uv[i] / O->us[i] : clip0(zl[v + i], zu[v + i]);
  }
  for (int i = 0; i < O->np; i++) {
    int v = pvar(O) + i;
    z[v] = p ? (p[i] - O->po[i]) / O->ps[i] : clip0(zl[v], zu[v]);
  }
  if (O->free_tf) z[tfvar(O)] = O->tf_val / O->tfs;
  return 0;
}

/* ---- solution -------------------------------------------------------------------------------- */

void ocp_solution_free(OcpSolution *s) {
  hl_free(s->t);
  hl_free(s->x);
  hl_free(s->u);
  hl_free(s->p);
  hl_free(s->lam_dyn);
  hl_free(s->lam_path);
  hl_free(s->nlp.z);
  hl_free(s->nlp.g);
  hl_free(s->nlp.lambda);
  memset(s, 0, sizeof *s);
}

int ocp_solve(OcpProblem *O, const double *z0, const NlpSolveOptions *opt, OcpSolution *sol) {
  memset(sol, 0, sizeof *sol);
  if (!O->nlp) return fail(O, "ocp: solve before ocp_transcribe");
  NlpProblem *P = O->nlp;
  int n = nlp_n(P), m = nlp_m(P), N = O->N, d = O->deg, nx = O->nx, nu = O->nu;
  int npts = N * d + 1;
  sol->nlp.z = hl_malloc(sizeof(double) * (size_t)n);
  sol->nlp.g = hl_malloc(sizeof(double) * ((size_t)m + 1));
  sol->nlp.lambda = hl_malloc(sizeof(double) * ((size_t)m + 1));
  sol->t = hl_malloc(sizeof(double) * (size_t)npts);
  sol->x = hl_malloc(sizeof(double) * (size_t)npts * (size_t)nx);
  sol->u = hl_malloc(sizeof(double) * ((size_t)N * (size_t)nu + 1));
  sol->p = hl_malloc(sizeof(double) * ((size_t)O->np + 1));
  sol->lam_dyn = hl_malloc(sizeof(double) * (size_t)N * (size_t)d * (size_t)nx);
  sol->lam_path = hl_malloc(sizeof(double) * ((size_t)N * (size_t)O->m_path + 1));
  if (!sol->nlp.z || !sol->nlp.g || !sol->nlp.lambda || !sol->t || !sol->x || !sol->u ||
      !sol->p || !sol->lam_dyn || !sol->lam_path) {
    ocp_solution_free(sol);
    sol->nlp.status = NLP_NOMEM;
    return fail(O, "ocp: out of memory");
  }
  memcpy(sol->nlp.z, z0, sizeof(double) * (size_t)n);
  int st = nlp_solve_ipopt(P, opt, &sol->nlp);
  const double *z = sol->nlp.z;
  sol->N = N;
  sol->d = d;
  sol->nx = nx;
  sol->nu = nu;
  sol->np = O->np;
  sol->m_path = O->m_path;
  memcpy(sol->tau, O->tau, sizeof O->tau);
  sol->t0 = O->t0;
  sol->tf = O->free_tf ? z[tfvar(O)] * O->tfs : O->tf_val;
  double h = (sol->tf - sol->t0) / N;
  for (int i = 0; i < npts; i++) {
    int k = i / d, j = i % d;
    sol->t[i] = sol->t0 + (k + O->tau[j]) * h;
    int v = xvar(O, k, j);
    for (int c = 0; c < nx; c++) sol->x[(size_t)i * nx + c] = z[v + c] * O->xs[c];
  }
  for (int k = 0; k < N; k++)
    for (int c = 0; c < nu; c++) sol->u[(size_t)k * nu + c] = z[uvar(O, k) + c] * O->us[c];
  for (int c = 0; c < O->np; c++) sol->p[c] = z[pvar(O) + c] * O->ps[c] + O->po[c];
  int rpi = rows_per_interval(O);
  for (int k = 0; k < N; k++) {
    for (int j = 1; j <= d; j++)
      for (int c = 0; c < nx; c++)
        sol->lam_dyn[((size_t)k * d + (j - 1)) * nx + c] =
            sol->nlp.lambda[k * rpi + O->m_path + (j - 1) * nx + c] / O->xs[c] * O->obj_scale;
    for (int c = 0; c < O->m_path; c++)
      sol->lam_path[(size_t)k * O->m_path + c] =
          sol->nlp.lambda[k * rpi + c] / O->path_scale[c] * O->obj_scale;
  }
  sol->obj = sol->nlp.obj * O->obj_scale;
  return st;
}

static int interval_of(const OcpSolution *s, double t, double *sloc) {
  double h = (s->tf - s->t0) / s->N;
  int k = (int)floor((t - s->t0) / h);
  if (k < 0) k = 0;
  if (k >= s->N) k = s->N - 1;
  *sloc = (t - (s->t0 + k * h)) / h;
  return k;
}

void ocp_solution_x(const OcpSolution *s, double t, double *x) {
  double sl, l[OCP_MAX_DEGREE + 1];
  int k = interval_of(s, t, &sl);
  ocp_radau_basis(s->d, s->tau, sl, l);
  for (int c = 0; c < s->nx; c++) {
    double v = 0;
    for (int r = 0; r <= s->d; r++) v += l[r] * s->x[((size_t)k * s->d + r) * s->nx + c];
    x[c] = v;
  }
}

void ocp_solution_u(const OcpSolution *s, double t, double *u) {
  double sl;
  int k = interval_of(s, t, &sl);
  for (int c = 0; c < s->nu; c++) u[c] = s->u[(size_t)k * s->nu + c];
}

/* Forward simulation: interval by interval (controls are discontinuous at mesh points), the
 * right-hand side using the interval's control whatever time CVODES probes. */
typedef struct {
  const OcpProblem *O;
  const OcpSolution *s;
  int k;
  double *w, *u, *dv, *pv;
} SimCtx;

static int sim_rhs(double t, const double *y, double *yd, void *ud) {
  SimCtx *c = ud;
  const OcpProblem *O = c->O;
  int d = O->deg;
  double h = (c->s->tf - c->s->t0) / O->N;
  double sl = (t - (c->s->t0 + c->k * h)) / h, l[OCP_MAX_DEGREE + 1];
  ocp_radau_basis(d, O->tau, sl, l);
  for (int i = 0; i < O->nd; i++) {
    double v = 0;
    for (int r = 0; r <= d; r++) v += l[r] * O->data[((size_t)c->k * d + r) * O->nd + i];
    c->dv[i] = v;
  }
  const double *in[5] = {y, c->u, c->pv, c->dv, &t};
  double *out[1] = {yd};
  sx_func_eval(O->f_ode, in, out, c->w);
  return 0;
}

int ocp_verify_explicit(OcpProblem *O, const OcpSolution *s, double *max_dev) {
  *max_dev = NAN;
  if (!O->f_ode) return fail(O, "ocp: verification needs explicit dynamics");
  if (!s->x) return fail(O, "ocp: verification needs a solution");
  int nx = O->nx, d = O->deg;
  SimCtx c = {O, s, 0, NULL, NULL, NULL, NULL};
  c.w = hl_malloc(sizeof(double) * (sx_func_work(O->f_ode) + 1));
  c.dv = hl_malloc(sizeof(double) * ((size_t)O->nd + 1));
  double *y = hl_malloc(sizeof(double) * (size_t)nx);
  int rc = -1;
  if (!c.w || !c.dv || !y) {
    fail(O, "ocp: out of memory");
    goto done;
  }
  c.pv = s->p;
  memcpy(y, s->x, sizeof(double) * (size_t)nx);
  OdeSpec sp = {.n = nx, .rhs = sim_rhs, .ud = &c, .rtol = 1e-10, .atol = 1e-10};
  char err[300];
  OdeSolver *ode = ode_new(&sp, s->t0, y, err, sizeof err);
  if (!ode) {
    fail(O, "ocp: %s", err);
    goto done;
  }
  double dev = 0, h = (s->tf - s->t0) / O->N;
  for (int k = 0; k < O->N; k++) {
    c.k = k;
    c.u = s->u + (size_t)k * O->nu;
    ode_reinit(ode, s->t0 + k * h, y);
    for (int j = 1; j <= d; j++) {
      double t;
      int st = ode_advance(ode, s->t0 + (k + O->tau[j]) * h, &t, y);
      if (st < 0) {
        fail(O, "ocp: forward simulation: %s", ode_message(ode));
        ode_free(ode);
        goto done;
      }
      const double *xr = s->x + ((size_t)k * d + j) * nx;
      for (int i = 0; i < nx; i++) dev = fmax(dev, fabs(y[i] - xr[i]));
    }
  }
  ode_free(ode);
  *max_dev = dev;
  rc = 0;
done:
  hl_free(c.w);
  hl_free(c.dv);
  hl_free(y);
  return rc;
}
