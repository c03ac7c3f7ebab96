/* ocp.c: the description of an optimal control problem on an expression graph (symbols,
 * dynamics, constraints, costs, bounds, scaling); ocp_radau.c transcribes it. */
#include "hypoload/ocp.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "ocp_impl.h"

int ocp_fail(OcpProblem *O, int code, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  hl_verror(&O->err, code, fmt, ap);
  va_end(ap);
  return code;
}

double *ocp_filled(int n, double v) {
  double *a = hl_malloc(sizeof(double) * ((size_t)n + 1));
  if (a)
    for (int i = 0; i < n; i++) a[i] = v;
  return a;
}

const char *ocp_error(const OcpProblem *O) { return O->err.msg; }
const HlError *ocp_last_error(const OcpProblem *O) { return &O->err; }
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
                    const char *const *u_names, HlError *err) {
  if (!g || nx < 1 || nu < 0 || np < 0 || nd < 0) {
    hl_error(err, HL_ERR_INPUT, "ocp: invalid sizes (expected a graph, nx >= 1, nu, np, nd >= 0)");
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
  O->xlb = ocp_filled(nx, -NLP_INF);
  O->xub = ocp_filled(nx, NLP_INF);
  O->x0lb = ocp_filled(nx, -NLP_INF);
  O->x0ub = ocp_filled(nx, NLP_INF);
  O->xflb = ocp_filled(nx, -NLP_INF);
  O->xfub = ocp_filled(nx, NLP_INF);
  O->ulb = ocp_filled(nu, -NLP_INF);
  O->uub = ocp_filled(nu, NLP_INF);
  O->plb = ocp_filled(np, -NLP_INF);
  O->pub = ocp_filled(np, NLP_INF);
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
    hl_error(err, HL_ERR_GRAPH, "ocp: cannot make symbols: %s", sx_graph_error(g));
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
  hl_error(err, HL_ERR_NOMEM, "ocp: out of memory");
  return ocp_free(O);
}

/* ---- definition ------------------------------------------------------------------------------ */

static int set_dyn(OcpProblem *O, const Sx *f, int kind) {
  if (!f) return ocp_fail(O, HL_ERR_INPUT, "ocp: dynamics: expected %d expressions", O->nx);
  hl_free(O->dyn);
  O->dyn = hl_malloc(sizeof(Sx) * (size_t)O->nx);
  if (!O->dyn) return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  for (int i = 0; i < O->nx; i++) {
    if (!sx_valid(f[i]))
      return ocp_fail(O, HL_ERR_INPUT, "ocp: dynamics expression %d is invalid", i);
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
  if (!q) return HL_ERR_NOMEM;
  *(void **)arr = q;
  memcpy((char *)q + sz * (size_t)old, src, sz * (size_t)m);
  return 0;
}

static int add_names(char ***names, int old, int m, const char *name) {
  char **q = hl_realloc(*names, sizeof(char *) * (size_t)(old + m + 1));
  if (!q) return HL_ERR_NOMEM;
  *names = q;
  for (int i = 0; i < m; i++) {
    char b[96];
    snprintf(b, sizeof b, "%s[%d]", name ? name : "path", i);
    q[old + i] = dupstr(b);
    if (!q[old + i]) return HL_ERR_NOMEM;
  }
  return 0;
}

int ocp_add_path(OcpProblem *O, int m, const Sx *g, const double *lb, const double *ub,
                 const double *scale, const char *name) {
  if (m < 1 || !g)
    return ocp_fail(O, HL_ERR_INPUT, "ocp: path constraint '%s': expected m >= 1 expressions",
                    name ? name : "");
  double *l = ocp_filled(m, 0), *u = ocp_filled(m, 0), *s = ocp_filled(m, 1);
  if (!l || !u || !s) {
    hl_free(l);
    hl_free(u);
    hl_free(s);
    return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  }
  for (int i = 0; i < m; i++) {
    if (lb) l[i] = lb[i];
    if (ub) u[i] = ub[i];
    if (scale) s[i] = scale[i];
    if (!sx_valid(g[i]) || !(l[i] <= u[i]) || !(s[i] > 0)) {
      hl_free(l);
      hl_free(u);
      hl_free(s);
      return ocp_fail(O, HL_ERR_INPUT,
                      "ocp: path constraint '%s'[%d]: expected a valid expression, lb <= ub and "
                      "a positive scale",
                      name ? name : "", i);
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
  if (rc) return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  O->m_path += m;
  return 0;
}

int ocp_set_lagrange(OcpProblem *O, Sx L, OcpQuadrature q) {
  if (!sx_valid(L)) return ocp_fail(O, HL_ERR_INPUT, "ocp: Lagrange cost: invalid expression");
  O->L = L;
  O->has_L = 1;
  O->quad = q;
  return 0;
}

int ocp_set_mayer(OcpProblem *O, Sx M) {
  if (!sx_valid(M)) return ocp_fail(O, HL_ERR_INPUT, "ocp: Mayer cost: invalid expression");
  O->M = M;
  O->has_M = 1;
  return 0;
}

int ocp_add_boundary(OcpProblem *O, int m, const Sx *e, const double *lb, const double *ub,
                     const char *name) {
  if (m < 1 || !e)
    return ocp_fail(O, HL_ERR_INPUT, "ocp: boundary constraint: expected m >= 1 expressions");
  int old = O->m_bnd;
  for (int i = 0; i < m; i++)
    if (!sx_valid(e[i]) || (lb && ub && !(lb[i] <= ub[i])))
      return ocp_fail(O, HL_ERR_INPUT,
                      "ocp: boundary constraint '%s'[%d]: expected a valid expression and lb <= ub",
                      name ? name : "", i);
  double *l = ocp_filled(m, 0), *u = ocp_filled(m, 0);
  if (!l || !u) {
    hl_free(l);
    hl_free(u);
    return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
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
  if (rc) return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  O->m_bnd += m;
  return 0;
}

int ocp_set_time(OcpProblem *O, double t0, double tf) {
  if (!isfinite(t0) || !isfinite(tf) || !(tf > t0))
    return ocp_fail(O, HL_ERR_INPUT, "ocp: time horizon: expected finite t0 < tf, got [%g, %g]", t0,
                    tf);
  O->t0 = t0;
  O->tf_val = tf;
  O->free_tf = 0;
  return 0;
}

int ocp_set_free_time(OcpProblem *O, double t0, double tf_guess, double lb, double ub) {
  if (!isfinite(t0) || !(lb > t0) || !(ub >= lb) || !isfinite(ub) || !(tf_guess > t0))
    return ocp_fail(O, HL_ERR_INPUT,
                    "ocp: free final time: expected t0 < tf_lb <= tf_ub (finite) and a guess "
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
    if (isnan(l) || isnan(u) || l > u)
      return ocp_fail(O, HL_ERR_INPUT, "ocp: %s bounds [%d]: lb > ub", what, i);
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
  if (!*dst) return HL_ERR_NOMEM;
  memcpy(*dst, src, sizeof(double) * (size_t)n);
  return 0;
}

int ocp_set_param_affine(OcpProblem *O, int on) {
  O->p_affine = on;
  return 0;
}

int ocp_set_scaling(OcpProblem *O, int on, const double *xs, const double *us, const double *ps,
                    double obj_scale) {
  if (!(obj_scale > 0)) return ocp_fail(O, HL_ERR_INPUT, "ocp: objective scale must be positive");
  const double *arrs[3] = {xs, us, ps};
  int ns[3] = {O->nx, O->nu, O->np};
  for (int a = 0; a < 3; a++)
    for (int i = 0; arrs[a] && i < ns[a]; i++)
      if (!(arrs[a][i] > 0) || !isfinite(arrs[a][i]))
        return ocp_fail(O, HL_ERR_INPUT, "ocp: scale factors must be positive and finite");
  O->scaling = on;
  O->obj_scale = obj_scale;
  if (copy_opt(&O->xs_user, xs, O->nx) || copy_opt(&O->us_user, us, O->nu) ||
      copy_opt(&O->ps_user, ps, O->np))
    return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  return 0;
}
