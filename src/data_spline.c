/* data_spline.c: B-spline basis, evaluation, banded solver, cubic B-spline interpolation and
 * penalised least-squares fitting. */
#include <math.h>
#include <string.h>

#include "data_impl.h"

#define KMAX 7 /* highest degree (heptic, GCV half-order 4) */

DataSpline *data_spline_alloc(int k, size_t ncoef) {
  DataSpline *s = hl_calloc(1, sizeof *s);
  if (!s) return NULL;
  s->degree = k;
  s->ncoef = ncoef;
  s->knots = hl_malloc((ncoef + (size_t)k + 1) * sizeof(double));
  s->coef = hl_malloc(ncoef * sizeof(double));
  if (!s->knots || !s->coef) return data_spline_free(s);
  return s;
}

DataSpline *data_spline_free(DataSpline *s) {
  if (s) {
    hl_free(s->knots);
    hl_free(s->coef);
    hl_free(s);
  }
  return NULL;
}

size_t data_find_span(const double *U, int k, size_t ncoef, double x) {
  size_t lo = (size_t)k, hi = ncoef; /* answer in [k, ncoef-1] */
  if (x >= U[ncoef]) {
    size_t mu = ncoef - 1;
    while (mu > (size_t)k && U[mu] >= U[mu + 1]) mu--; /* last non-empty span */
    return mu;
  }
  if (x <= U[k]) {
    size_t mu = (size_t)k;
    while (mu + 1 < ncoef && U[mu + 1] <= U[k]) mu++; /* first non-empty span */
    return mu;
  }
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (x < U[mid]) hi = mid;
    else lo = mid;
  }
  return lo;
}

/* Nonzero basis functions and derivatives (Piegl & Tiller, The NURBS Book, algorithm A2.3). */
void data_basis_ders(const double *U, int k, size_t mu, double x, int nd, double *ders) {
  double ndu[KMAX + 1][KMAX + 1], left[KMAX + 1], right[KMAX + 1], a[2][KMAX + 1];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= k; j++) {
    left[j] = x - U[mu + 1 - (size_t)j];
    right[j] = U[mu + (size_t)j] - x;
    double saved = 0.0;
    for (int r = 0; r < j; r++) {
      ndu[j][r] = right[r + 1] + left[j - r];
      double tmp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * tmp;
      saved = left[j - r] * tmp;
    }
    ndu[j][j] = saved;
  }
  int w = k + 1;
  for (int j = 0; j <= k; j++) ders[j] = ndu[j][k];
  for (int r = 0; r <= k; r++) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int q = 1; q <= nd; q++) {
      double d = 0.0;
      int rk = r - q, pk = k - q;
      if (r >= q) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      int j1 = rk >= -1 ? 1 : -rk, j2 = (r - 1 <= pk) ? q - 1 : k - r;
      for (int j = j1; j <= j2; j++) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][q] = -a[s1][q - 1] / ndu[pk + 1][r];
        d += a[s2][q] * ndu[r][pk];
      }
      ders[q * w + r] = d;
      int t = s1;
      s1 = s2;
      s2 = t;
    }
  }
  double f = k;
  for (int q = 1; q <= nd; q++) {
    for (int j = 0; j <= k; j++) ders[q * w + j] *= f;
    f *= (k - q);
  }
}

void data_spline_eval(const DataSpline *s, double x, int nd, double *d) {
  int k = s->degree;
  if (nd > k) {
    for (int q = k + 1; q <= nd; q++) d[q] = 0.0;
    nd = k;
  }
  double ders[(KMAX + 1) * (KMAX + 1)];
  size_t mu = data_find_span(s->knots, k, s->ncoef, x);
  data_basis_ders(s->knots, k, mu, x, nd, ders);
  for (int q = 0; q <= nd; q++) {
    double v = 0.0;
    for (int r = 0; r <= k; r++) v += ders[q * (k + 1) + r] * s->coef[mu - (size_t)k + (size_t)r];
    d[q] = v;
  }
}

int data_band_solve(size_t n, int kl, int ku, double *ab, double *b, size_t nrhs) {
  int kw = kl + ku; /* upper bandwidth of U after row interchanges */
  for (size_t j = 0; j < n; j++) {
    size_t last = j + (size_t)kl < n ? j + (size_t)kl : n - 1;
    size_t piv = j;
    double best = fabs(*data_band_at(ab, kl, ku, j, j));
    for (size_t i = j + 1; i <= last; i++) {
      double v = fabs(*data_band_at(ab, kl, ku, i, j));
      if (v > best) {
        best = v;
        piv = i;
      }
    }
    if (best == 0.0) return -1;
    size_t cend = j + (size_t)kw < n ? j + (size_t)kw : n - 1;
    if (piv != j) {
      for (size_t c = j; c <= cend; c++) {
        double *p = data_band_at(ab, kl, ku, j, c), *q = data_band_at(ab, kl, ku, piv, c);
        double t = *p;
        *p = *q;
        *q = t;
      }
      for (size_t r = 0; r < nrhs; r++) {
        double t = b[r * n + j];
        b[r * n + j] = b[r * n + piv];
        b[r * n + piv] = t;
      }
    }
    double pv = *data_band_at(ab, kl, ku, j, j);
    for (size_t i = j + 1; i <= last; i++) {
      double *lij = data_band_at(ab, kl, ku, i, j);
      if (*lij == 0.0) continue;
      double l = *lij / pv;
      *lij = 0.0;
      for (size_t c = j + 1; c <= cend; c++)
        *data_band_at(ab, kl, ku, i, c) -= l * *data_band_at(ab, kl, ku, j, c);
      for (size_t r = 0; r < nrhs; r++) b[r * n + i] -= l * b[r * n + j];
    }
  }
  for (size_t r = 0; r < nrhs; r++) {
    double *x = b + r * n;
    for (size_t i = n; i-- > 0;) {
      double v = x[i];
      size_t cend = i + (size_t)kw < n ? i + (size_t)kw : n - 1;
      for (size_t c = i + 1; c <= cend; c++) v -= *data_band_at(ab, kl, ku, i, c) * x[c];
      x[i] = v / *data_band_at(ab, kl, ku, i, i);
    }
  }
  return 0;
}

static int check_times(const double *t, size_t n) {
  for (size_t i = 0; i < n; i++)
    if (!isfinite(t[i]) || (i && !(t[i] > t[i - 1]))) return -1;
  return 0;
}

int data_bspline_interp(const double *t, const double *y, size_t n, DataSpline **out) {
  *out = NULL;
  if (n < 2 || check_times(t, n)) return HL_ERR_INPUT;
  for (size_t i = 0; i < n; i++)
    if (!isfinite(y[i])) return HL_ERR_INPUT;
  int k = n >= 4 ? 3 : (int)n - 1;
  DataSpline *s = data_spline_alloc(k, n);
  if (!s) return HL_ERR_NOMEM;
  double *U = s->knots;
  for (int j = 0; j <= k; j++) {
    U[j] = t[0];
    U[n + (size_t)j] = t[n - 1];
  }
  for (size_t j = 0; j + 4 < n && k == 3; j++) U[4 + j] = t[2 + j]; /* not-a-knot: skip t1, t[n-2] */
  int kl = 3, ku = 3;
  size_t ldab = (size_t)(2 * kl + ku + 1);
  double *ab = hl_calloc(ldab * n, sizeof(double));
  if (!ab) {
    data_spline_free(s);
    return HL_ERR_NOMEM;
  }
  double ders[(KMAX + 1) * (KMAX + 1)];
  for (size_t i = 0; i < n; i++) {
    /* not-a-knot: t_i (2 <= i <= n-3) is knot i+2, so its span needs no search */
    size_t mu = k == 3 && i >= 2 && i + 3 <= n ? i + 2 : data_find_span(U, k, n, t[i]);
    data_basis_ders(U, k, mu, t[i], 0, ders);
    for (int r = 0; r <= k; r++) *data_band_at(ab, kl, ku, i, mu - (size_t)k + (size_t)r) = ders[r];
  }
  memcpy(s->coef, y, n * sizeof(double));
  return data_spline_solve(s, n, kl, ku, ab, out);
}

int data_bspline_fit(const double *t, const double *y, const double *w, size_t n, size_t nint,
                     double lambda, DataSpline **out) {
  *out = NULL;
  if (n < 2 || nint < 1 || check_times(t, n) || !(lambda >= 0)) return HL_ERR_INPUT;
  const int k = 3;
  size_t nc = nint + 3;
  DataSpline *s = data_spline_alloc(k, nc);
  if (!s) return HL_ERR_NOMEM;
  double *U = s->knots, a = t[0], b = t[n - 1], H = (b - a) / (double)nint;
  for (int j = 0; j <= k; j++) {
    U[j] = a;
    U[nc + (size_t)j] = b;
  }
  for (size_t j = 1; j < nint; j++) U[3 + j] = a + (double)j * H;
  int kl = 3, ku = 3;
  size_t ldab = (size_t)(2 * kl + ku + 1);
  double *ab = hl_calloc(ldab * nc, sizeof(double));
  if (!ab) {
    data_spline_free(s);
    return HL_ERR_NOMEM;
  }
  memset(s->coef, 0, nc * sizeof(double));
  double ders[(KMAX + 1) * (KMAX + 1)];
  for (size_t i = 0; i < n; i++) {
    double wi = w ? w[i] : 1.0;
    size_t mu = data_find_span(U, k, nc, t[i]);
    data_basis_ders(U, k, mu, t[i], 0, ders);
    for (int r = 0; r <= k; r++) {
      size_t ci = mu - 3 + (size_t)r;
      s->coef[ci] += wi * ders[r] * y[i];
      for (int q = 0; q <= k; q++) *data_band_at(ab, kl, ku, ci, mu - 3 + (size_t)q) += wi * ders[r] * ders[q];
    }
  }
  if (lambda > 0) { /* integral of s''^2: B'' is linear on each interval, 2-point Gauss is exact */
    const double g = 0.5 / sqrt(3.0);
    for (size_t iv = 0; iv < nint; iv++) {
      double x0 = U[3 + iv], x1 = U[4 + iv], mid = 0.5 * (x0 + x1), h = x1 - x0;
      for (int gp = 0; gp < 2; gp++) {
        double x = mid + (gp ? g : -g) * h;
        data_basis_ders(U, k, 3 + iv, x, 2, ders);
        for (int r = 0; r <= k; r++)
          for (int q = 0; q <= k; q++)
            *data_band_at(ab, kl, ku, iv + (size_t)r, iv + (size_t)q) +=
                lambda * 0.5 * h * ders[2 * 4 + r] * ders[2 * 4 + q];
      }
    }
  }
  return data_spline_solve(s, nc, kl, ku, ab, out);
}

int data_spline_solve(DataSpline *s, size_t n, int kl, int ku, double *ab, DataSpline **out) {
  int st = data_band_solve(n, kl, ku, ab, s->coef, 1);
  hl_free(ab);
  if (st) {
    data_spline_free(s);
    return HL_ERR_NUMERIC;
  }
  *out = s;
  return 0;
}
