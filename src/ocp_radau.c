/* ocp_radau.c: Legendre-Gauss-Radau collocation (points and coefficients, computed) and the
 * transcription of an OcpProblem into an NLP with it: guesses, solve, solution. */
#include <math.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ocp.h"
#include "ocp_impl.h"

/* P_d(x) - P_{d-1}(x) and its derivative by the three-term recurrence, in long double. */
static void radau_poly(int d, long double x, long double *val, long double *der) {
  long double p0 = 1, p1 = x, d0 = 0, d1 = 1; /* P_0, P_1 and derivatives */
  if (d == 1) {
    *val = p1 - p0;
    *der = d1 - d0;
    return;
  }
  for (int k = 1; k < d; k++) {
    long double p2 = ((2 * k + 1) * x * p1 - k * p0) / (k + 1);
    long double d2 = d0 + (2 * k + 1) * p1; /* P'_{k+1} = P'_{k-1} + (2k+1) P_k */
    p0 = p1;
    p1 = p2;
    d0 = d1;
    d1 = d2;
  }
  *val = p1 - p0;
  *der = d1 - d0;
}

int ocp_radau(int d, double *tau_out, double *C, double *D, double *B) {
  if (d < 1 || d > OCP_MAX_DEGREE) return HL_ERR_INPUT;
  long double tau[OCP_MAX_DEGREE + 1];
  tau[0] = 0;
  /* The d roots of P_d - P_{d-1} on (-1, 1] (x = 1 is one of them), found by Newton's method
   * with deflation by the roots already found, started from Chebyshev-like points. Newton in
   * long double converges to below double rounding in a few steps for d <= 5. */
  long double roots[OCP_MAX_DEGREE];
  for (int i = 0; i < d; i++) {
    long double x = -cosl((long double)M_PI * (2 * i + 1) / (2 * d + 1));
    if (i == d - 1) x = 1;
    for (int it = 0; it < 100; it++) {
      long double v, dv;
      radau_poly(d, x, &v, &dv);
      long double s = 0;
      for (int k = 0; k < i; k++) s += 1 / (x - roots[k]);
      long double step = v / (dv - v * s);
      x -= step;
      if (fabsl(step) < 1e-19L) break;
    }
    roots[i] = x;
  }
  /* sort ascending (insertion) and map to [0, 1] */
  for (int i = 1; i < d; i++)
    for (int k = i; k > 0 && roots[k] < roots[k - 1]; k--) {
      long double t = roots[k];
      roots[k] = roots[k - 1];
      roots[k - 1] = t;
    }
  for (int i = 0; i < d; i++) tau[i + 1] = (roots[i] + 1) / 2;
  tau[d] = 1; /* exact */
  int n = d + 1;
  /* barycentric weights w_r = 1 / prod_{m != r} (tau_r - tau_m) */
  long double w[OCP_MAX_DEGREE + 1];
  for (int r = 0; r < n; r++) {
    long double p = 1;
    for (int m = 0; m < n; m++)
      if (m != r) p *= tau[r] - tau[m];
    w[r] = 1 / p;
  }
  if (tau_out)
    for (int r = 0; r < n; r++) tau_out[r] = (double)tau[r];
  /* C[r][j] = l_r'(tau_j) = (w_r / w_j) / (tau_j - tau_r) for r != j; the diagonal makes each
   * column sum to zero (the derivative of sum_r l_r = 1). */
  if (C)
    for (int j = 0; j < n; j++) {
      long double diag = 0;
      for (int r = 0; r < n; r++) {
        if (r == j) continue;
        long double c = (w[r] / w[j]) / (tau[j] - tau[r]);
        C[r * n + j] = (double)c;
        diag -= c;
      }
      C[j * n + j] = (double)diag;
    }
  /* D[r] = l_r(1): 1 for the last point (tau_d = 1), 0 for the others */
  if (D)
    for (int r = 0; r < n; r++) D[r] = r == d ? 1.0 : 0.0;
  /* B[r] = integral of l_r: expand l_r in monomials (degree <= 5, exact in long double) */
  if (B)
    for (int r = 0; r < n; r++) {
      long double c[OCP_MAX_DEGREE + 2] = {1}; /* coefficients of prod (s - tau_m), ascending */
      int deg = 0;
      for (int m = 0; m < n; m++) {
        if (m == r) continue;
        for (int k = deg + 1; k >= 0; k--)
          c[k] = (k > 0 ? c[k - 1] : 0) - tau[m] * c[k];
        deg++;
      }
      long double s = 0;
      for (int k = 0; k <= deg; k++) s += c[k] / (k + 1);
      B[r] = (double)(s * w[r]);
    }
  return 0;
}

void ocp_radau_basis(int d, const double *tau, double s, double *l) {
  for (int r = 0; r <= d; r++) {
    double v = 1;
    for (int m = 0; m <= d; m++)
      if (m != r) v *= (s - tau[m]) / (tau[r] - tau[m]);
    l[r] = v;
  }
}

/* Point-function input layout: [x | s | u | p | d | t | h]. */
static int IS(const OcpProblem *O) { return O->nx; }
static int IU(const OcpProblem *O) { return 2 * O->nx; }
static int IP(const OcpProblem *O) { return 2 * O->nx + O->nu; }
static int ID(const OcpProblem *O) { return 2 * O->nx + O->nu + O->np; }
static int IT(const OcpProblem *O) { return ID(O) + O->nd; }
static int NW(const OcpProblem *O) { return IT(O) + 2; }

/* ---- transcription --------------------------------------------------------------------------- */

/* s = max(|lb|, |ub|) over the finite bounds; 1 when unbounded or zero. */
static double bound_scale(double lb, double ub) {
  double s = 0;
  if (lb > -NLP_INF) s = fabs(lb);
  if (ub < NLP_INF && fabs(ub) > s) s = fabs(ub);
  return s > 0 ? s : 1;
}

int ocp_control_index(const OcpProblem *O, int k, int i) {
  return O->nlp && k >= 0 && k < O->N && i >= 0 && i < O->nu ? ocp_layout_u(&O->layout, k) + i : -1;
}
double ocp_control_scale(const OcpProblem *O, int i) {
  return O->nlp && i >= 0 && i < O->nu ? O->us[i] : 0;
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
      var[a] = ocp_layout_x(&O->layout, k, j) + c;
      coef[a++] = O->xs[c];
    } else if (c < IU(O)) { /* s = sum_r C[r][j] X_{k,r} */
      int i = c - IS(O);
      for (int r = 0; r < n1; r++) {
        double cr = O->C[r * n1 + j];
        if (cr == 0) continue;
        var[a] = ocp_layout_x(&O->layout, k, r) + i;
        coef[a++] = cr * O->xs[i];
      }
    } else if (c < IP(O)) {
      int i = c - IU(O);
      var[a] = ocp_layout_u(&O->layout, k < O->N ? k : O->N - 1) + i;
      coef[a++] = O->us[i];
    } else if (c < ID(O)) {
      int i = c - IP(O);
      var[a] = ocp_layout_p(&O->layout) + i;
      coef[a++] = O->ps[i];
      b[c] = O->po[i];
    } else if (c < IT(O)) {
      b[c] = O->data[(size_t)point * O->nd + (c - ID(O))];
    } else if (c == IT(O)) { /* t = t0 + c_t (tf - t0) */
      if (O->free_tf) {
        b[c] = O->t0 * (1 - c_t);
        var[a] = ocp_layout_tf(&O->layout);
        coef[a++] = c_t * O->tfs;
      } else {
        b[c] = O->t0 + (k + O->tau[j]) * h;
      }
    } else { /* h = (tf - t0) / N */
      if (O->free_tf) {
        b[c] = -O->t0 / O->N;
        var[a] = ocp_layout_tf(&O->layout);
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
  HlError err = {0};
  Sx *w = hl_malloc(sizeof(Sx) * (size_t)nw);
  Sx *xdv = hl_malloc(sizeof(Sx) * (size_t)nx);
  Sx *res = hl_malloc(sizeof(Sx) * (size_t)(nx + O->m_path + 2));
  Sx *ep = hl_malloc(sizeof(Sx) * (size_t)(2 * nx + O->np + 1));
  Sx *eo = hl_malloc(sizeof(Sx) * (size_t)(O->m_bnd + 2));
  const char **names = hl_malloc(sizeof(char *) * (size_t)(nx + O->m_path + O->m_bnd + 2));
  int rc = HL_OK;
  if (!w || !xdv || !res || !ep || !eo || !names) {
    rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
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
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: substituting the state derivative failed: %s",
                    sx_graph_error(O->g));
      goto done;
    }
  }
  for (int i = 0; i < nx; i++) names[i] = O->x_names[i];
  O->f_coll = nlp_sxfn_new("collocation", (uint32_t)nw, w, (uint32_t)nx, res, 1, names, &err);
  if (!O->f_coll) {
    rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: dynamics: %s", err.msg);
    goto done;
  }
  /* mesh function: path constraints (xdot substituted) and h*L when the quadrature is MESH */
  int nm = 0;
  if (O->m_path > 0) {
    if (sx_substitute((uint32_t)O->m_path, O->path, (uint32_t)nx, O->xdot, xdv, res)) {
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: substituting the state derivative failed: %s",
                    sx_graph_error(O->g));
      goto done;
    }
    for (int i = 0; i < O->m_path; i++) names[i] = O->path_names[i];
    nm = O->m_path;
  }
  Sx hL = {0};
  if (O->has_L) {
    Sx Ls;
    if (sx_substitute(1, &O->L, (uint32_t)nx, O->xdot, xdv, &Ls)) {
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: substituting the state derivative failed: %s",
                    sx_graph_error(O->g));
      goto done;
    }
    hL = sx_mul(O->h, Ls);
  }
  if (O->has_L && O->quad == OCP_QUAD_MESH) {
    res[nm] = hL;
    names[nm++] = "lagrange";
  }
  if (nm > 0) {
    O->f_mesh = nlp_sxfn_new("mesh", (uint32_t)nw, w, (uint32_t)nm, res, 1, names, &err);
    if (!O->f_mesh) {
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: path constraints: %s", err.msg);
      goto done;
    }
  }
  if (O->has_L && O->quad == OCP_QUAD_RADAU) {
    names[0] = "lagrange";
    O->f_quad = nlp_sxfn_new("quadrature", (uint32_t)nw, w, 1, &hL, 1, names, &err);
    if (!O->f_quad) {
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: Lagrange cost: %s", err.msg);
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
                            names, &err);
    if (!O->f_bnd) {
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: end-point terms: %s", err.msg);
      goto done;
    }
  }
  /* explicit dynamics as a plain function for forward simulation */
  if (O->dyn_kind == DYN_EXPLICIT) {
    SxVec in[5] = {{"x", (uint32_t)nx, O->x}, {"u", (uint32_t)O->nu, O->u},
                   {"p", (uint32_t)O->np, O->p}, {"d", (uint32_t)O->nd, O->d},
                   {"t", 1, &O->t}};
    SxVec out = {"f", (uint32_t)nx, O->dyn};
    HlError se = {0};
    O->f_ode = sx_func_new("ode", 5, in, 1, &out, &se);
    if (!O->f_ode) {
      rc = ocp_fail(O, HL_ERR_GRAPH, "ocp: explicit dynamics: %s", se.msg);
      goto done;
    }
  }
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
  if (O->nlp) return ocp_fail(O, HL_ERR_INPUT, "ocp: already transcribed");
  if (N < 1 || d < 1 || d > OCP_MAX_DEGREE)
    return ocp_fail(O, HL_ERR_INPUT,
                    "ocp: mesh: expected N >= 1 intervals and degree 1..%d, got N = %d, d = %d",
                    OCP_MAX_DEGREE, N, d);
  if (O->dyn_kind == DYN_NONE) return ocp_fail(O, HL_ERR_INPUT, "ocp: no dynamics set");
  if (!O->has_L && !O->has_M)
    return ocp_fail(O, HL_ERR_INPUT, "ocp: no cost (Lagrange or Mayer) set");
  O->N = N;
  O->deg = d;
  ocp_layout_init(&O->layout, N, d, O->nx, O->nu, O->np, O->free_tf, O->m_path);
  ocp_radau(d, O->tau, O->C, NULL, O->B);
  int nx = O->nx, nu = O->nu, np = O->np, n1 = d + 1;
  /* scale factors */
  O->xs = ocp_filled(nx, 1);
  O->us = ocp_filled(nu, 1);
  O->ps = ocp_filled(np, 1);
  O->po = ocp_filled(np, 0);
  O->data = hl_calloc((size_t)(N * d + 1) * (size_t)O->nd + 1, sizeof(double));
  if (!O->xs || !O->us || !O->ps || !O->po || !O->data)
    return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  O->tfs = 1;
  if (O->scaling) {
    for (int i = 0; i < nx; i++)
      O->xs[i] = O->xs_user ? O->xs_user[i] : bound_scale(O->xlb[i], O->xub[i]);
    for (int i = 0; i < nu; i++)
      O->us[i] = O->us_user ? O->us_user[i] : bound_scale(O->ulb[i], O->uub[i]);
    for (int i = 0; i < np; i++) {
      O->ps[i] = O->ps_user ? O->ps_user[i] : bound_scale(O->plb[i], O->pub[i]);
      /* docs/FORMULATION.md 6.6: static parameters with finite bounds map onto [-0.5, 0.5] */
      if (O->p_affine && O->plb[i] > -NLP_INF && O->pub[i] < NLP_INF && O->pub[i] > O->plb[i]) {
        O->ps[i] = O->pub[i] - O->plb[i];
        O->po[i] = 0.5 * (O->pub[i] + O->plb[i]);
      }
    }
    if (O->free_tf) O->tfs = bound_scale(O->tf_lb, O->tf_ub);
  }
  int built = build_functions(O);
  if (built) return built;
  const OcpLayout *L = &O->layout;
  int n = ocp_layout_n_vars(L);
  int m = ocp_layout_n_interval_rows(L) + O->m_bnd;
  O->nlp = nlp_new(n, m);
  if (!O->nlp) return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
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
      int v = ocp_layout_x(L, k, j);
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
    for (int i = 0; i < nu; i++) SETB(ocp_layout_u(L, k) + i, O->ulb[i], O->uub[i], O->us[i]);
  for (int i = 0; i < np; i++)
    SETB(ocp_layout_p(L) + i, O->plb[i] - O->po[i], O->pub[i] - O->po[i], O->ps[i]);
  if (O->free_tf) SETB(ocp_layout_tf(L), O->tf_lb, O->tf_ub, O->tfs);
#undef SETB
  /* row bounds */
  double *gl = nlp_gl(P), *gu = nlp_gu(P);
  for (int k = 0; k < N; k++)
    for (int i = 0; i < O->m_path; i++) {
      double s = O->path_scale[i];
      int r = ocp_layout_path_row(L, k, i);
      gl[r] = O->path_lb[i] <= -NLP_INF ? -NLP_INF : O->path_lb[i] / s;
      gu[r] = O->path_ub[i] >= NLP_INF ? NLP_INF : O->path_ub[i] / s;
    }
  for (int i = 0; i < O->m_bnd; i++) {
    gl[ocp_layout_boundary_row(L, i)] = O->bnd_lb[i];
    gu[ocp_layout_boundary_row(L, i)] = O->bnd_ub[i];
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
  int rc = HL_OK;
  if (!rows || !scl || !mb || !mptr || !mvar || !mcoef || !cc) {
    hl_free(cc);
    rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
    goto done;
  }
  cc->nx = nx;
  cc->jr = hl_malloc(sizeof(int) * (size_t)(2 * nx));
  cc->jc = hl_malloc(sizeof(int) * (size_t)(2 * nx));
  if (!cc->jr || !cc->jc || nlp_own(P, cc, cont_free)) {
    cont_free(cc);
    rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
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
    rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: could not add blocks");
    goto done;
  }
  O->used_coll = used_inputs(nlp_sxfn(O->f_coll));
  if (O->f_mesh) O->used_mesh = used_inputs(nlp_sxfn(O->f_mesh));
  if (O->f_quad) O->used_quad = used_inputs(nlp_sxfn(O->f_quad));
  O->quad_j = hl_malloc(sizeof(int) * (size_t)n1);
  if (!O->used_coll || (O->f_mesh && !O->used_mesh) || (O->f_quad && !O->used_quad) ||
      !O->quad_j) {
    rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
    goto done;
  }
  for (int j = 0; j < n1; j++)
    if (fabs(O->B[j]) > 1e-14) O->quad_j[O->n_quad_j++] = j;
  double objw = 1 / O->obj_scale;
  NlpInMap map;
  /* instances in the order of the rows: per interval path, collocation, continuity */
  for (int k = 0; k < N; k++) {
    if (O->f_mesh) {
      build_map(O, k, 0, O->used_mesh, &map, &mb, &mptr, &mvar, &mcoef);
      if (nlp_add_instance(P, O->blk_mesh, ocp_layout_path_row(L, k, 0), objw, &map, k))
        goto add_fail;
    }
    for (int j = 1; j <= d; j++) {
      build_map(O, k, j, O->used_coll, &map, &mb, &mptr, &mvar, &mcoef);
      if (nlp_add_instance(P, O->blk_coll, ocp_layout_collocation_row(L, k, j), 1.0, &map, k))
        goto add_fail;
    }
    for (int i = 0; i < nx; i++) {
      mptr[i] = i;
      mvar[i] = ocp_layout_x(L, k + 1, 0) + i;
      mcoef[i] = O->xs[i];
      mptr[nx + i] = nx + i;
      mvar[nx + i] = ocp_layout_x(L, k, d) + i;
      mcoef[nx + i] = O->xs[i];
    }
    mptr[2 * nx] = 2 * nx;
    NlpInMap cm = {NULL, mptr, mvar, mcoef};
    if (nlp_add_instance(P, O->blk_cont, ocp_layout_continuity_row(L, k), 1.0, &cm, k))
      goto add_fail;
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
      mvar[a] = ocp_layout_x(L, 0, 0) + i;
      mcoef[a++] = O->xs[i];
    }
    for (int i = 0; i < nx; i++, c++) {
      mptr[c] = a;
      mvar[a] = ocp_layout_x(L, N, 0) + i;
      mcoef[a++] = O->xs[i];
    }
    for (int i = 0; i < np; i++, c++) {
      mptr[c] = a;
      mvar[a] = ocp_layout_p(L) + i;
      mcoef[a++] = O->ps[i];
    }
    mptr[c] = a;
    mb[c] = 0;
    for (int q = 0; q < c; q++) mb[q] = 0;
    for (int i = 0; i < np; i++) mb[2 * nx + i] = O->po[i];
    if (O->free_tf) {
      mvar[a] = ocp_layout_tf(L);
      mcoef[a++] = O->tfs;
    } else {
      mb[c] = O->tf_val;
    }
    mptr[c + 1] = a;
    NlpInMap bm = {mb, mptr, mvar, mcoef};
    if (nlp_add_instance(P, O->blk_bnd, ocp_layout_boundary_row(L, 0), objw, &bm, -1))
      goto add_fail;
  }
  /* names of variables for messages: "q0 at point 7" */
  HlError err = {0};
  if (nlp_finalize(P, &err)) {
    rc = ocp_fail(O, HL_ERR_INTERNAL, "ocp: %s", err.msg);
    goto done;
  }
  goto done;
add_fail:
  rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: could not add an instance (out of memory)");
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
  if (!O->nlp) return ocp_fail(O, HL_ERR_INPUT, "ocp: code generation before ocp_transcribe");
  double t0 = nlp_now();
  NlpSxFn *fs[4] = {O->f_coll, O->f_mesh, O->f_quad, O->f_bnd};
  int worst = 0;
  HlError err = {0};
  for (int i = 0; i < 4; i++) {
    if (!fs[i]) continue;
    int rc = nlp_sxfn_compile(fs[i], opts, &err);
    if (rc < 0) {
      O->build_s += nlp_now() - t0;
      return ocp_fail(O, HL_ERR_TOOL, "ocp: %s", err.msg);
    }
    if (rc > worst) worst = rc;
  }
  O->build_s += nlp_now() - t0;
  return worst;
}

int ocp_set_data(OcpProblem *O, int i, const double *dv) {
  if (!O->nlp) return ocp_fail(O, HL_ERR_INPUT, "ocp: set data after ocp_transcribe");
  int np_ = ocp_n_points(O);
  if (i < 0 || i >= np_)
    return ocp_fail(O, HL_ERR_INPUT, "ocp: data point %d out of range (0..%d)", i, np_ - 1);
  int d = O->deg;
  for (int c = 0; c < O->nd; c++) {
    if (!isfinite(dv[c]))
      return ocp_fail(O, HL_ERR_INPUT, "ocp: data at point %d, entry %d is not finite", i, c);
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
  if (!O->nlp) return ocp_fail(O, HL_ERR_INPUT, "ocp: guess before ocp_transcribe");
  if ((x || u) && (nt < 1 || !t))
    return ocp_fail(O, HL_ERR_INPUT, "ocp: guess: expected nt >= 1 times");
  for (int i = 1; (x || u) && i < nt; i++)
    if (!(t[i] > t[i - 1]))
      return ocp_fail(O, HL_ERR_INPUT, "ocp: guess: times must increase (at %d)", i);
  const double *zl = nlp_zl(O->nlp), *zu = nlp_zu(O->nlp);
  int nx = O->nx, d = O->deg;
  double xv[1024], uv[1024];
  if (nx > 1024 || O->nu > 1024)
    return ocp_fail(O, HL_ERR_INPUT, "ocp: guess: too many states or controls");
  double h = (O->tf_val - O->t0) / O->N;
  for (int k = 0; k <= O->N; k++)
    for (int j = 0; j < (k < O->N ? d + 1 : 1); j++) {
      int v = ocp_layout_x(&O->layout, k, j);
      double tq = O->t0 + (k + O->tau[j]) * h;
      if (x) interp_row(nt, t, x, nx, nx, tq, xv);
      for (int i = 0; i < nx; i++)
        z[v + i] = x ? xv[i] / O->xs[i] : clip0(zl[v + i], zu[v + i]);
    }
  for (int k = 0; k < O->N; k++) {
    int v = ocp_layout_u(&O->layout, k);
    if (u) interp_row(nt, t, u, O->nu, O->nu, O->t0 + k * h, uv);
    for (int i = 0; i < O->nu; i++) z[v + i] = u ? uv[i] / O->us[i] : clip0(zl[v + i], zu[v + i]);
  }
  for (int i = 0; i < O->np; i++) {
    int v = ocp_layout_p(&O->layout) + i;
    z[v] = p ? (p[i] - O->po[i]) / O->ps[i] : clip0(zl[v], zu[v]);
  }
  if (O->free_tf) z[ocp_layout_tf(&O->layout)] = O->tf_val / O->tfs;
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
  if (!O->nlp) return ocp_fail(O, HL_ERR_INPUT, "ocp: solve before ocp_transcribe");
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
    return ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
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
  sol->tf = O->free_tf ? z[ocp_layout_tf(&O->layout)] * O->tfs : O->tf_val;
  double h = (sol->tf - sol->t0) / N;
  for (int i = 0; i < npts; i++) {
    int k = i / d, j = i % d;
    sol->t[i] = sol->t0 + (k + O->tau[j]) * h;
    int v = ocp_layout_x(&O->layout, k, j);
    for (int c = 0; c < nx; c++) sol->x[(size_t)i * nx + c] = z[v + c] * O->xs[c];
  }
  for (int k = 0; k < N; k++)
    for (int c = 0; c < nu; c++)
      sol->u[(size_t)k * nu + c] = z[ocp_layout_u(&O->layout, k) + c] * O->us[c];
  for (int c = 0; c < O->np; c++) sol->p[c] = z[ocp_layout_p(&O->layout) + c] * O->ps[c] + O->po[c];
  for (int k = 0; k < N; k++) {
    for (int j = 1; j <= d; j++) {
      int r = ocp_layout_collocation_row(&O->layout, k, j);
      for (int c = 0; c < nx; c++)
        sol->lam_dyn[((size_t)k * d + (j - 1)) * nx + c] =
            sol->nlp.lambda[r + c] / O->xs[c] * O->obj_scale;
    }
    int r = ocp_layout_path_row(&O->layout, k, 0);
    for (int c = 0; c < O->m_path; c++)
      sol->lam_path[(size_t)k * O->m_path + c] =
          sol->nlp.lambda[r + c] / O->path_scale[c] * O->obj_scale;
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
