/* so.c: static optimisation of one frame — the box-constrained least-norm problem solved on its
 * dual — and the muscle force per unit activation (non-physiological, De Groote, Thelen). */
#include "hypoload/so.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/muscle.h"
#include "hypoload/sx.h"

enum { SO_QP_MAX_ITER = 500 };

/* ---- the quadratic programme ------------------------------------------------------------ */
size_t so_qp_work(int nact, int ndof) {
  return (size_t)ndof * ndof + 5 * (size_t)ndof + 2 * (size_t)nact;
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* x(lambda) and the dual value phi = sum (x^2 - x u) + lambda'b, u = A'lambda */
static double primal(const SoQp *p, const double *b, const double *lam, double *x, double *u) {
  double phi = 0;
  for (int i = 0; i < p->nact; i++) {
    double s = 0;
    for (int j = 0; j < p->ndof; j++) s += p->A[(size_t)j * p->nact + i] * lam[j];
    u[i] = s;
    x[i] = clampd(0.5 * s, p->lo[i], p->hi[i]);
    phi += x[i] * x[i] - x[i] * s;
  }
  for (int j = 0; j < p->ndof; j++) phi += lam[j] * b[j];
  return phi;
}

static double residual(const SoQp *p, const double *b, const double *x, double *g) {
  double worst = 0;
  for (int j = 0; j < p->ndof; j++) {
    double s = 0;
    for (int i = 0; i < p->nact; i++) s += p->A[(size_t)j * p->nact + i] * x[i];
    g[j] = b[j] - s;
    if (fabs(g[j]) > worst) worst = fabs(g[j]);
  }
  return worst;
}

/* Cholesky of the n x n matrix H (lower part, in place); 0 or -1 when not positive */
static int cholesky(int n, double *H) {
  for (int j = 0; j < n; j++) {
    double d = H[j * n + j];
    for (int k = 0; k < j; k++) d -= H[j * n + k] * H[j * n + k];
    if (!(d > 0)) return -1;
    d = sqrt(d);
    H[j * n + j] = d;
    for (int i = j + 1; i < n; i++) {
      double s = H[i * n + j];
      for (int k = 0; k < j; k++) s -= H[i * n + k] * H[j * n + k];
      H[i * n + j] = s / d;
    }
  }
  return 0;
}
static void chol_solve(int n, const double *L, double *x) {
  for (int i = 0; i < n; i++) {
    double s = x[i];
    for (int k = 0; k < i; k++) s -= L[i * n + k] * x[k];
    x[i] = s / L[i * n + i];
  }
  for (int i = n - 1; i >= 0; i--) {
    double s = x[i];
    for (int k = i + 1; k < n; k++) s -= L[k * n + i] * x[k];
    x[i] = s / L[i * n + i];
  }
}

int so_qp_solve(const SoQp *p, const double *b, double *lambda, double *x, double *resid,
                int *iters, double *work) {
  const int n = p->ndof, na = p->nact;
  for (int i = 0; i < na; i++)
    if (!(p->lo[i] <= p->hi[i]) || isnan(p->lo[i]) || isnan(p->hi[i])) return SO_QP_BAD;
  for (size_t k = 0; k < (size_t)n * na; k++)
    if (!isfinite(p->A[k])) return SO_QP_BAD;
  for (int j = 0; j < n; j++)
    if (!isfinite(b[j]) || !isfinite(lambda[j])) return SO_QP_BAD;
  double *H = work, *g = H + (size_t)n * n, *d = g + n, *lt = d + n;
  double *u = lt + n, *xt = u + na;
  double bscale = 0, ascale = 0;
  for (int j = 0; j < n; j++) bscale = fmax(bscale, fabs(b[j]));
  for (size_t k = 0; k < (size_t)n * na; k++) ascale = fmax(ascale, fabs(p->A[k]));
  const double tol = 1e-12 * (1 + bscale);
  double phi = primal(p, b, lambda, x, u), r = residual(p, b, x, g);
  /* Levenberg-style shift: small while full Newton steps are taken, raised when the free
   * controls do not span every row (the step then would run off along a flat direction) */
  double mu_floor = 1e-14 * ascale * ascale + 1e-300, mu = mu_floor;
  int it = 0, st = SO_QP_NOT_MET, stall = 0;
  for (; it < SO_QP_MAX_ITER; it++) {
    if (r <= tol) {
      st = SO_QP_OK;
      break;
    }
    int ok = 0;
    for (int tries = 0; tries < 40 && !ok; tries++) {
      for (int j = 0; j < n; j++)
        for (int k = 0; k <= j; k++) {
          double s = 0;
          for (int i = 0; i < na; i++) {
            double v = 0.5 * u[i];
            if (v > p->lo[i] && v < p->hi[i])
              s += p->A[(size_t)j * na + i] * p->A[(size_t)k * na + i];
          }
          H[j * n + k] = 0.5 * s + (j == k ? mu : 0);
        }
      ok = cholesky(n, H) == 0;
      if (!ok) mu *= 100;
    }
    if (!ok) break;
    memcpy(d, g, sizeof *d * (size_t)n);
    chol_solve(n, H, d);
    double slope = 0;
    for (int j = 0; j < n; j++) slope += g[j] * d[j];
    /* backtracking on the dual (concave) */
    double t = 1, phit = phi;
    int accepted = 0;
    for (int ls = 0; ls < 60; ls++, t *= 0.5) {
      for (int j = 0; j < n; j++) lt[j] = lambda[j] + t * d[j];
      phit = primal(p, b, lt, xt, u);
      if (phit >= phi + 1e-4 * t * slope) {
        accepted = 1;
        break;
      }
    }
    if (!accepted) {
      if (++stall > 3) break;
      mu = fmax(mu * 1000, 1e-8 * ascale * ascale);
      primal(p, b, lambda, xt, u); /* u back at lambda */
      continue;
    }
    stall = 0;
    mu = t == 1 ? fmax(mu_floor, mu * 0.01) : mu * 10;
    memcpy(lambda, lt, sizeof *lambda * (size_t)n);
    memcpy(x, xt, sizeof *x * (size_t)na);
    phi = phit;
    r = residual(p, b, x, g);
  }
  /* the dual iterate leaves x on the bounds it needs: recompute u for the caller's x */
  primal(p, b, lambda, x, u);
  r = residual(p, b, x, g);
  if (r <= 1e4 * tol) st = SO_QP_OK; /* 1e-8 relative: far below any force that matters */
  if (resid) *resid = r;
  if (iters) *iters = it;
  return st;
}

/* ---- muscle force per unit activation ---------------------------------------------------- */
struct SoCurves {
  SxFunc *f; /* (lm, vm) -> (f_L, f_V) */
  double *w;
};

SoCurves *so_curves_new(HlError *err) {
  SoCurves *c = hl_calloc(1, sizeof *c);
  SxGraph *g = sx_graph_new();
  if (!c || !g) {
    hl_free(c);
    sx_graph_free(g);
    hl_error(err, HL_ERR_NOMEM, "out of memory for the muscle curves");
    return NULL;
  }
  Sx lm = sx_sym(g, "lm"), vm = sx_sym(g, "vm");
  Sx fl = muscle_curve_active_length(lm), fv = muscle_curve_velocity(vm);
  SxVec in[2] = {{"lm", 1, &lm}, {"vm", 1, &vm}}, out[2] = {{"fl", 1, &fl}, {"fv", 1, &fv}};
  HlError e;
  c->f = sx_func_new("so_curves", 2, in, 2, out, &e);
  sx_graph_free(g);
  if (!c->f || !(c->w = hl_malloc(sizeof(double) * (sx_func_work(c->f) + 1)))) {
    hl_error(err, c->f ? HL_ERR_NOMEM : e.code, "muscle curves: %s", c->f ? "out of memory" : e.msg);
    return so_curves_free(c);
  }
  return c;
}

SoCurves *so_curves_free(SoCurves *c) {
  if (c) {
    sx_func_free(c->f);
    hl_free(c->w);
    hl_free(c);
  }
  return NULL;
}

static double prop(const OsimMuscle *mu, const char *name, double dflt) {
  for (int i = 0; i < mu->nprops; i++)
    if (strcmp(mu->props[i].name, name) == 0 && isfinite(mu->props[i].value)) return mu->props[i].value;
  return dflt;
}

/* Thelen 2003's force-velocity relation, as OpenSim's Thelen2003Muscle writes it at full
 * activation: normalised velocity v (per v_max) from f_V, inverted in closed form on each
 * branch, linear beyond the concentric asymptote and beyond thr * Flen. */
static double thelen_fv(double v, double af, double flen, double thr) {
  /* concentric (v <= 0): v = (f - 1) / (1 + f / af)  =>  f = (1 + v) / (1 - v / af) */
  if (v <= 0) {
    if (v > -1) return (1 + v) / (1 - v / af);
    /* below f = 0 the curve is continued along its tangent at f = 0 (v = -1) */
    double dvdf = (1 + 1 / af) / 1.0; /* dv/df at f = 0: (1 + f/af + (1 - f)/af)/(1+f/af)^2 */
    return (v + 1) / dvdf;
  }
  /* eccentric: v = (f - 1)(flen - 1) / ((2 + 2/af)(flen - f)) */
  double c = 2 + 2 / af, f0 = thr * flen;
  double v0 = (f0 - 1) * (flen - 1) / (c * (flen - f0));
  if (v < v0) {
    double k = v * c;
    return (k * flen + flen - 1) / (flen - 1 + k);
  }
  double dvdf = (flen - 1) / c * ((flen - f0) + (f0 - 1)) / ((flen - f0) * (flen - f0));
  return f0 + (v - v0) / dvdf;
}

int so_muscle_unit_force(const OsimModel *m, int k, SoMode mode, const SoCurves *curves,
                         double l_mt, double v_mt, double *f_unit, HlError *err) {
  const OsimMuscle *mu = &m->muscles[k];
  double f0 = mu->max_isometric_force;
  if (!(f0 > 0) || !isfinite(f0)) {
    return hl_error(err, HL_ERR_INPUT, "%s:%d: muscle '%s': max_isometric_force %g (expected a positive "
                    "force)", m->file, mu->line, mu->name, f0);
  }
  if (mode == SO_NONPHYSIOLOGICAL) {
    *f_unit = f0;
    return HL_OK;
  }
  double lo = mu->optimal_fiber_length, ls = mu->tendon_slack_length;
  double al = isfinite(mu->pennation_angle_at_optimal) ? mu->pennation_angle_at_optimal : 0;
  double vmax = mu->max_contraction_velocity > 0 ? mu->max_contraction_velocity : 10.0;
  if (!(lo > 0) || !(ls > 0) || !isfinite(lo + ls) || !(al >= 0 && al < M_PI / 2)) {
    return hl_error(err, HL_ERR_INPUT, "%s:%d: muscle '%s': optimal_fiber_length %g m, tendon_slack_length "
                    "%g m, pennation %g rad (expected positive lengths and a pennation in [0, pi/2))",
                    m->file, mu->line, mu->name, lo, ls, al);
  }
  if (!isfinite(l_mt) || !isfinite(v_mt)) {
    return hl_error(err, HL_ERR_INPUT, "%s:%d: muscle '%s': path length %g m, speed %g m/s (not finite)",
                    m->file, mu->line, mu->name, l_mt, v_mt);
  }
  double along = l_mt - ls, width = lo * sin(al);
  if (along <= 0.01 * lo) { /* slack tendon longer than the path: the fibre cannot pull */
    *f_unit = 0;
    return SO_UNIT_FORCE_SLACK;
  }
  double lm = sqrt(along * along + width * width), cosa = along / lm;
  double lmn = lm / lo, vmn = v_mt * cosa / (vmax * lo);
  double fl, fv;
  if (mode == SO_DEGROOTE) {
    if (!curves) {
      return hl_error(err, HL_ERR_INPUT, "muscle '%s': De Groote curves not compiled", mu->name);
    }
    double out[2];
    const double *in[2] = {&lmn, &vmn};
    double *o[2] = {&out[0], &out[1]};
    sx_func_eval(curves->f, in, o, curves->w);
    fl = out[0], fv = out[1];
  } else {
    double ksh = prop(mu, "KshapeActive", 0.45), af = prop(mu, "Af", 0.25);
    double flen = prop(mu, "Flen", 1.4), thr = prop(mu, "fv_linear_extrap_threshold", 0.95);
    fl = exp(-(lmn - 1) * (lmn - 1) / ksh);
    fv = thelen_fv(vmn, af, flen, thr);
    if (fv < 0) fv = 0;
  }
  *f_unit = f0 * fl * fv * cosa;
  return HL_OK;
}
