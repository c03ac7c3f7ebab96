/* path_poly.c: polynomial surrogates of muscle-tendon length in the spanned coordinates —
 * basis, evaluation, sample poses and least-squares fitting (docs/FORMULATION.md section 5). */
#include "hypoload/path.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"

/* LAPACK least squares (Householder QR), Fortran calling convention. */
extern void dgels_(const char *trans, const int *m, const int *n, const int *nrhs, double *a,
                   const int *lda, double *b, const int *ldb, double *work, const int *lwork,
                   int *info);

int path_poly_n_coef(int n_dof, int order) {
  if (n_dof < 1 || n_dof > PATH_POLY_MAX_DOF || order < 0 || order > PATH_POLY_MAX_ORDER) return 0;
  long c = 1; /* binom(order + n_dof, n_dof) */
  for (int i = 1; i <= n_dof; i++) c = c * (order + i) / i;
  return (int)c;
}

/* ORDER POLY_EXPONENTS: e1 outermost ... e4 innermost, each up to what the total leaves. */
int path_poly_exponents(int n_dof, int order, unsigned char *exps) {
  int nc = path_poly_n_coef(n_dof, order);
  if (!nc) return 0;
  int k = 0;
  int lim[PATH_POLY_MAX_DOF];
  for (int i = 0; i < PATH_POLY_MAX_DOF; i++) lim[i] = i < n_dof ? order : 0;
  for (int e1 = 0; e1 <= lim[0]; e1++)
    for (int e2 = 0; e2 <= (lim[1] ? lim[1] - e1 : 0); e2++)
      for (int e3 = 0; e3 <= (lim[2] ? lim[2] - e1 - e2 : 0); e3++)
        for (int e4 = 0; e4 <= (lim[3] ? lim[3] - e1 - e2 - e3 : 0); e4++) {
          unsigned char e[4] = {(unsigned char)e1, (unsigned char)e2, (unsigned char)e3,
                                (unsigned char)e4};
          memcpy(exps + (size_t)k * n_dof, e, (size_t)n_dof);
          k++;
        }
  return k == nc ? nc : 0;
}

/* Rows of the design matrices at one pose: phi[k] = prod_i q_i^e_ik and
 * dphi[i*nc + k] = d phi_k / d q_i (e*q^(e-1) only for e >= 1: 0*q^-1 would be NaN at q = 0). */
static void basis_row(int n_dof, int order, int nc, const unsigned char *exps, const double *q,
                      double *phi, double *dphi) {
  double pw[PATH_POLY_MAX_DOF][PATH_POLY_MAX_ORDER + 1];
  for (int i = 0; i < n_dof; i++) {
    pw[i][0] = 1;
    for (int e = 1; e <= order; e++) pw[i][e] = pw[i][e - 1] * q[i];
  }
  for (int k = 0; k < nc; k++) {
    const unsigned char *e = exps + (size_t)k * n_dof;
    double v = 1;
    for (int i = 0; i < n_dof; i++) v *= pw[i][e[i]];
    phi[k] = v;
    if (!dphi) continue;
    for (int i = 0; i < n_dof; i++) {
      double d = 0;
      if (e[i] >= 1) {
        d = e[i] * pw[i][e[i] - 1];
        for (int j = 0; j < n_dof; j++)
          if (j != i) d *= pw[j][e[j]];
      }
      dphi[(size_t)i * nc + k] = d;
    }
  }
}

int path_poly_eval(int n_dof, int order, const double *coef, const double *q, double *length,
                   double *moment_arm) {
  unsigned char exps[PATH_POLY_MAX_COEF * PATH_POLY_MAX_DOF];
  double phi[PATH_POLY_MAX_COEF], dphi[PATH_POLY_MAX_COEF * PATH_POLY_MAX_DOF];
  int nc = path_poly_exponents(n_dof, order, exps);
  if (!nc) return -1;
  basis_row(n_dof, order, nc, exps, q, phi, dphi);
  double l = 0;
  for (int k = 0; k < nc; k++) l += coef[k] * phi[k];
  *length = l;
  for (int i = 0; moment_arm && i < n_dof; i++) {
    double s = 0;
    for (int k = 0; k < nc; k++) s += coef[k] * dphi[(size_t)i * nc + k];
    moment_arm[i] = -s; /* OpenSim sign: d = -dl/dq */
  }
  return 0;
}

/* Deterministic generator (splitmix64) so that fits are reproducible and cacheable. */
static uint64_t rng_next(uint64_t *s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
static double rng_uniform(uint64_t *s) { return (double)(rng_next(s) >> 11) * 0x1.0p-53; }

int path_poly_sample(int n_samples, int n_coords, const double *lo, const double *hi,
                     const unsigned char *stratified, uint64_t seed, double *q) {
  if (n_samples < 1 || n_coords < 1) return HL_ERR_INPUT;
  uint64_t s = seed;
  for (int c = 0; c < n_coords; c++) {
    double w = hi[c] - lo[c];
    if (!(w >= 0)) return HL_ERR_INPUT;
    for (int i = 0; i < n_samples; i++) {
      double u = rng_uniform(&s);
      /* stratified: one draw in each of n_samples equal strata; shuffled below */
      q[(size_t)i * n_coords + c] = stratified && stratified[c]
                                        ? lo[c] + w * ((double)i + u) / n_samples
                                        : lo[c] + w * u;
    }
    if (stratified && stratified[c])
      for (int i = n_samples - 1; i > 0; i--) { /* Fisher-Yates */
        int j = (int)(rng_next(&s) % (uint64_t)(i + 1));
        double t = q[(size_t)i * n_coords + c];
        q[(size_t)i * n_coords + c] = q[(size_t)j * n_coords + c];
        q[(size_t)j * n_coords + c] = t;
      }
  }
  return 0;
}

int path_poly_spanned(int n_samples, int n_coords, const double *moment_arm, double threshold,
                      unsigned char *spanned) {
  int count = 0;
  for (int c = 0; c < n_coords; c++) {
    double s = 0;
    for (int i = 0; i < n_samples; i++) s += moment_arm[(size_t)i * n_coords + c];
    spanned[c] = fabs(s) > threshold;
    count += spanned[c];
  }
  return count;
}

int path_poly_fit(int n_samples, int n_dof, const double *q, const double *length,
                  const double *moment_arm, int order, PathPolyFit *fit, HlError *err) {
  int nc = path_poly_n_coef(n_dof, order);
  if (!nc) {
    return hl_error(err, HL_ERR_INPUT,
                    "polynomial fit: %d coordinates, order %d (expected 1..%d and 0..%d)", n_dof,
                    order, PATH_POLY_MAX_DOF, PATH_POLY_MAX_ORDER);
  }
  int m = n_samples * (1 + n_dof);
  if (m < nc) {
    return hl_error(err, HL_ERR_INPUT, "polynomial fit: %d samples are too few for %d coefficients",
                    n_samples, nc);
  }
  unsigned char exps[PATH_POLY_MAX_COEF * PATH_POLY_MAX_DOF];
  path_poly_exponents(n_dof, order, exps);
  double *a = hl_malloc(sizeof(double) * (size_t)m * nc);   /* column-major, m x nc */
  double *b = hl_malloc(sizeof(double) * (size_t)m);
  double *row = hl_malloc(sizeof(double) * (size_t)nc * (1 + n_dof));
  double *work = NULL;
  int status = HL_ERR_INTERNAL;
  if (!a || !b || !row) {
    status = hl_error(err, HL_ERR_NOMEM, "polynomial fit: out of memory (%d x %d)", m, nc);
    goto done;
  }
  /* Rows: [A; G_1; ...; G_n] c = [l; d_1; ...; d_n] with G_i = -dphi/dq_i. */
  for (int s = 0; s < n_samples; s++) {
    basis_row(n_dof, order, nc, exps, q + (size_t)s * n_dof, row, row + nc);
    for (int k = 0; k < nc; k++) a[(size_t)k * m + s] = row[k];
    b[s] = length[s];
    for (int i = 0; i < n_dof; i++) {
      int r = n_samples * (1 + i) + s;
      for (int k = 0; k < nc; k++) a[(size_t)k * m + r] = -row[nc + (size_t)i * nc + k];
      b[r] = moment_arm[(size_t)s * n_dof + i];
    }
  }
  /* Equilibrate columns (monomials of order 9 span many decades), then QR least squares. */
  double scale[PATH_POLY_MAX_COEF];
  for (int k = 0; k < nc; k++) {
    double s2 = 0;
    for (int r = 0; r < m; r++) s2 += a[(size_t)k * m + r] * a[(size_t)k * m + r];
    scale[k] = s2 > 0 ? 1.0 / sqrt(s2) : 1.0;
    for (int r = 0; r < m; r++) a[(size_t)k * m + r] *= scale[k];
  }
  int nrhs = 1, info = 0, lwork = -1;
  double wq;
  dgels_("N", &m, &nc, &nrhs, a, &m, b, &m, &wq, &lwork, &info);
  lwork = (int)wq;
  work = hl_malloc(sizeof(double) * (size_t)(lwork > 1 ? lwork : 1));
  if (!work) {
    status = hl_error(err, HL_ERR_NOMEM, "polynomial fit: out of memory (LAPACK workspace)");
    goto done;
  }
  dgels_("N", &m, &nc, &nrhs, a, &m, b, &m, work, &lwork, &info);
  if (info != 0) {
    status = hl_error(err, HL_ERR_NUMERIC,
                      "polynomial fit: the design matrix is rank deficient (LAPACK dgels info %d); "
                      "the samples do not vary every spanned coordinate",
                      info);
    goto done;
  }
  memset(fit, 0, sizeof *fit);
  fit->n_dof = n_dof;
  fit->order = order;
  fit->n_coef = nc;
  for (int k = 0; k < nc; k++) fit->coef[k] = b[k] * scale[k];
  /* Errors on the fitting samples (RMS and max per output). */
  double se_l = 0, se_d[PATH_POLY_MAX_DOF] = {0};
  for (int s = 0; s < n_samples; s++) {
    double l, d[PATH_POLY_MAX_DOF];
    path_poly_eval(n_dof, order, fit->coef, q + (size_t)s * n_dof, &l, d);
    double el = fabs(l - length[s]);
    se_l += el * el;
    if (el > fit->max_length) fit->max_length = el;
    for (int i = 0; i < n_dof; i++) {
      double ed = fabs(d[i] - moment_arm[(size_t)s * n_dof + i]);
      se_d[i] += ed * ed;
      if (ed > fit->max_arm[i]) fit->max_arm[i] = ed;
    }
  }
  fit->rms_length = sqrt(se_l / n_samples);
  for (int i = 0; i < n_dof; i++) fit->rms_arm[i] = sqrt(se_d[i] / n_samples);
  status = 0;
done:
  hl_free(a);
  hl_free(b);
  hl_free(row);
  hl_free(work);
  return status;
}

int path_poly_fit_auto(int n_samples, int n_dof, const double *q, const double *length,
                       const double *moment_arm, const PathPolyOptions *opt, PathPolyFit *fit,
                       HlError *err) {
  PathPolyOptions def = path_poly_default_options();
  if (!opt) opt = &def;
  for (int p = opt->min_order; p <= opt->max_order; p++) {
    int rc = path_poly_fit(n_samples, n_dof, q, length, moment_arm, p, fit, err);
    if (rc != 0) return rc;
    double worst = 0;
    for (int i = 0; i < n_dof; i++)
      if (fit->rms_arm[i] > worst) worst = fit->rms_arm[i];
    fit->accepted = fit->rms_length <= opt->tol_length && worst <= opt->tol_moment_arm;
    if (fit->accepted) return 0;
  }
  return PATH_FIT_UNMET; /* the highest order is kept although the thresholds are not met */
}

PathPolyOptions path_poly_default_options(void) {
  PathPolyOptions o = {.min_order = 3, .max_order = 9, .tol_length = 0.003,
                       .tol_moment_arm = 0.003, .span_threshold = 1e-4};
  return o;
}
