/* data_gcvspl.c: natural smoothing splines of degree 2m-1 with the smoothing parameter chosen
 * by generalized cross-validation (Woltring 1986, Adv. Eng. Software 8:104-113; Craven & Wahba
 * 1979), written from the defining equations:
 *
 * The minimiser s of sum_i w_i (y_i - s(t_i))^2 + p * integral (s^(m))^2 is the natural spline
 * of degree 2m-1 with knots at the t_i, and s^(m) = sum_j gamma_j N_j with N_j the order-m
 * B-splines on t_j..t_{j+m} (j = 0..n-m-1). With D the scaled m-th divided differences,
 * (D f)_j = integral N_j f^(m) = (m-1)! (t_{j+m} - t_j) [t_j..t_{j+m}] f, and E_jk = integral N_j N_k,
 * the constraint D s = E gamma and stationarity give (the order-m form of Reinsch's algorithm)
 *     (E + p D W^-1 D^T) gamma = D y,    s = y - p W^-1 D^T gamma,
 * a banded SPD system of size n-m and half-bandwidth m. The influence matrix A (s = A y) has
 * tr(I - A) = p tr(M^-1 D W^-1 D^T), which needs only the band of M^-1 (Hutchinson & de Hoog
 * 1985 recursion on M = L D L^T). GCV(p) = (RSS/n) / (tr(I - A)/n)^2.
 * The fitted values are then interpolated by the natural spline (derivatives m..2m-2 zero at
 * both ends) in B-spline form. */
#include <math.h>
#include <string.h>

#include "data_impl.h"

#define MMAX 4

/* Gauss-Legendre nodes/weights on [-1, 1] for 1..5 points. */
static const double gl_x[5][5] = {{0},
                                  {-0.5773502691896257, 0.5773502691896257},
                                  {-0.7745966692414834, 0, 0.7745966692414834},
                                  {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526},
                                  {-0.9061798459386640, -0.5384693101056831, 0, 0.5384693101056831, 0.9061798459386640}};
static const double gl_w[5][5] = {{2},
                                  {1, 1},
                                  {0.5555555555555556, 0.8888888888888888, 0.5555555555555556},
                                  {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538},
                                  {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891}};

typedef struct {
  size_t n, N; /* data points, N = n - m unknowns */
  int m;
  const double *w;
  double *D;   /* N x (m+1): D[j*(m+1) + r] = coefficient of y_{j+r} */
  double *E;   /* N x (m+1): E(j, j+d) at E[j*(m+1) + d] */
  double *F;   /* N x (m+1): (D W^-1 D^T)(j, j+d) */
  double *L;   /* N x (m+1): L(j, j-d) at L[j*(m+1) + d], d >= 1 */
  double *Dg;  /* N: diagonal of the LDL^T factor */
  double *S;   /* N x (m+1): band of the inverse, S(j, j+d) */
  double *g;   /* N: gamma */
  double *s;   /* n: fitted values */
  double trE, trF;
} Gcv;

/* Order-m B-splines on the data knots (extended by fake knots beyond the ends so the basis
 * recursion never reads outside the array; the fake-knot functions are discarded). */
static int build_DE(Gcv *G, const double *t) {
  size_t n = G->n, N = G->N;
  int m = G->m, k = m - 1, W = m + 1;
  for (size_t j = 0; j < N; j++) {
    double scale = t[j + (size_t)m] - t[j];
    for (int q = 1; q < m; q++) scale *= q;
    for (int r = 0; r <= m; r++) {
      double den = 1.0;
      for (int l = 0; l <= m; l++)
        if (l != r) den *= t[j + (size_t)r] - t[j + (size_t)l];
      G->D[j * (size_t)W + (size_t)r] = scale / den;
    }
  }
  double *U = hl_malloc((n + 2 * (size_t)MMAX) * sizeof(double));
  if (!U) return HL_ERR_NOMEM;
  double h0 = t[1] - t[0], h1 = t[n - 1] - t[n - 2];
  for (int i = 0; i < MMAX; i++) {
    U[i] = t[0] - (double)(MMAX - i) * h0;
    U[MMAX + n + (size_t)i] = t[n - 1] + (double)(i + 1) * h1;
  }
  memcpy(U + MMAX, t, n * sizeof(double));
  memset(G->E, 0, N * (size_t)W * sizeof(double));
  double ders[64];
  for (size_t iv = 0; iv + 1 < n; iv++) {
    double a = t[iv], b = t[iv + 1], mid = 0.5 * (a + b), hh = 0.5 * (b - a);
    for (int gp = 0; gp < m; gp++) {
      double x = mid + gl_x[m - 1][gp] * hh, wq = gl_w[m - 1][gp] * hh;
      data_basis_ders(U, k, MMAX + iv, x, 0, ders);
      /* ders[r] = N_{iv - k + r} */
      for (int r = 0; r <= k; r++) {
        long j = (long)iv - k + r;
        if (j < 0 || j >= (long)N) continue;
        for (int q = r; q <= k; q++) {
          long l = (long)iv - k + q;
          if (l < 0 || l >= (long)N) continue;
          G->E[(size_t)j * (size_t)W + (size_t)(l - j)] += wq * ders[r] * ders[q];
        }
      }
    }
  }
  hl_free(U);
  /* F = D W^-1 D^T: rows j, l overlap in y indices max(j,l)..min(j,l)+m */
  G->trE = G->trF = 0;
  for (size_t j = 0; j < N; j++) {
    for (int d = 0; d <= m; d++) {
      size_t l = j + (size_t)d;
      double v = 0.0;
      if (l < N)
        for (int r = d; r <= m; r++) {
          size_t i = j + (size_t)r;
          v += G->D[j * (size_t)W + (size_t)r] * G->D[l * (size_t)W + (size_t)(r - d)] / (G->w ? G->w[i] : 1.0);
        }
      G->F[j * (size_t)W + (size_t)d] = v;
    }
    G->trE += G->E[j * (size_t)W];
    G->trF += G->F[j * (size_t)W];
  }
  return 0;
}

/* Solves with smoothing parameter p: fills gamma, s, and returns RSS and tr(I - A). */
static int solve_p(Gcv *G, const double *y, double p, double *rss, double *trIA) {
  size_t N = G->N, n = G->n;
  int m = G->m, W = m + 1;
  /* LDL^T of M = E + p F (half-bandwidth m) */
  for (size_t i = 0; i < N; i++) {
    size_t j0 = i >= (size_t)m ? i - (size_t)m : 0;
    for (size_t j = j0; j < i; j++) {
      size_t d = i - j;
      double v = G->E[j * (size_t)W + d] + p * G->F[j * (size_t)W + d];
      size_t k0 = j0 > (j >= (size_t)m ? j - (size_t)m : 0) ? j0 : (j >= (size_t)m ? j - (size_t)m : 0);
      for (size_t k = k0; k < j; k++)
        v -= G->L[i * (size_t)W + (i - k)] * G->L[j * (size_t)W + (j - k)] * G->Dg[k];
      G->L[i * (size_t)W + d] = v / G->Dg[j];
    }
    double v = G->E[i * (size_t)W] + p * G->F[i * (size_t)W];
    for (size_t k = j0; k < i; k++) {
      double l = G->L[i * (size_t)W + (i - k)];
      v -= l * l * G->Dg[k];
    }
    if (!(v > 0) || !isfinite(v)) return HL_ERR_NUMERIC;
    G->Dg[i] = v;
  }
  /* gamma = M^-1 D y */
  for (size_t j = 0; j < N; j++) {
    double v = 0.0;
    for (int r = 0; r <= m; r++) v += G->D[j * (size_t)W + (size_t)r] * y[j + (size_t)r];
    G->g[j] = v;
  }
  for (size_t i = 0; i < N; i++) {
    size_t j0 = i >= (size_t)m ? i - (size_t)m : 0;
    for (size_t k = j0; k < i; k++) G->g[i] -= G->L[i * (size_t)W + (i - k)] * G->g[k];
  }
  for (size_t i = 0; i < N; i++) G->g[i] /= G->Dg[i];
  for (size_t i = N; i-- > 0;) {
    size_t kend = i + (size_t)m < N ? i + (size_t)m : N - 1;
    for (size_t k = i + 1; k <= kend; k++) G->g[i] -= G->L[k * (size_t)W + (k - i)] * G->g[k];
  }
  /* s = y - p W^-1 D^T gamma */
  memcpy(G->s, y, n * sizeof(double));
  for (size_t j = 0; j < N; j++)
    for (int r = 0; r <= m; r++) {
      size_t i = j + (size_t)r;
      G->s[i] -= p * G->D[j * (size_t)W + (size_t)r] * G->g[j] / (G->w ? G->w[i] : 1.0);
    }
  double R = 0.0;
  for (size_t i = 0; i < n; i++) {
    double e = y[i] - G->s[i];
    R += (G->w ? G->w[i] : 1.0) * e * e;
  }
  *rss = R;
  if (trIA) {
    /* band of M^-1: S(i,j) = delta_ij / D_i - sum_{k=i+1}^{i+m} L(k,i) S(k,j), j >= i */
    for (size_t i = N; i-- > 0;) {
      size_t kend = i + (size_t)m < N ? i + (size_t)m : N - 1;
      for (size_t jj = kend + 1; jj-- > i;) {
        double v = jj == i ? 1.0 / G->Dg[i] : 0.0;
        for (size_t k = i + 1; k <= kend; k++) {
          double skj = k <= jj ? G->S[k * (size_t)W + (jj - k)] : G->S[jj * (size_t)W + (k - jj)];
          v -= G->L[k * (size_t)W + (k - i)] * skj;
        }
        G->S[i * (size_t)W + (jj - i)] = v;
      }
    }
    double tr = 0.0;
    for (size_t i = 0; i < N; i++) {
      tr += G->S[i * (size_t)W] * G->F[i * (size_t)W];
      for (int d = 1; d <= m && i + (size_t)d < N; d++)
        tr += 2.0 * G->S[i * (size_t)W + (size_t)d] * G->F[i * (size_t)W + (size_t)d];
    }
    *trIA = p * tr;
  }
  return 0;
}

static double gcv_value(size_t n, double rss, double trIA) {
  double den = trIA / (double)n;
  return den > 0 ? (rss / (double)n) / (den * den) : INFINITY;
}

/* Natural spline of degree 2m-1 through (t_i, v_i). */
static int natural_interp(const double *t, const double *v, size_t n, int m, DataSpline **out) {
  int K = 2 * m - 1;
  size_t nc = n + (size_t)K - 1;
  DataSpline *s = data_spline_alloc(K, nc);
  if (!s) return HL_ERR_NOMEM;
  double *U = s->knots;
  for (int j = 0; j <= K; j++) {
    U[j] = t[0];
    U[nc + (size_t)j] = t[n - 1];
  }
  for (size_t i = 1; i + 1 < n; i++) U[(size_t)K + i] = t[i];
  /* rows are ordered so every nonzero lies within m-1 of the diagonal (interior rows span
   * cols i..i+2m-2 at row m-1+i; end-condition rows likewise); m leaves a margin */
  int kl = m, ku = m;
  size_t ldab = (size_t)(2 * kl + ku + 1);
  double *ab = hl_calloc(ldab * nc, sizeof(double));
  if (!ab) {
    data_spline_free(s);
    return HL_ERR_NOMEM;
  }
  double ders[64];
  size_t row = 0;
  int w = K + 1;
  /* start: value, then derivatives m..2m-2 at t0 */
  size_t mu = data_find_span(U, K, nc, t[0]);
  data_basis_ders(U, K, mu, t[0], 2 * m - 2, ders);
  for (int r = 0; r <= K; r++) *data_band_at(ab, kl, ku, row, mu - (size_t)K + (size_t)r) = ders[r];
  s->coef[row++] = v[0];
  for (int q = m; q <= 2 * m - 2; q++) {
    for (int r = 0; r <= K; r++) *data_band_at(ab, kl, ku, row, mu - (size_t)K + (size_t)r) = ders[q * w + r];
    s->coef[row++] = 0.0;
  }
  for (size_t i = 1; i + 1 < n; i++) {
    size_t mi = (size_t)K + i; /* t_i is knot K+i and t_i < t_{i+1}: its span, no search */
    data_basis_ders(U, K, mi, t[i], 0, ders);
    for (int r = 0; r <= K; r++) *data_band_at(ab, kl, ku, row, mi - (size_t)K + (size_t)r) = ders[r];
    s->coef[row++] = v[i];
  }
  mu = data_find_span(U, K, nc, t[n - 1]);
  data_basis_ders(U, K, mu, t[n - 1], 2 * m - 2, ders);
  for (int q = 2 * m - 2; q >= m; q--) {
    for (int r = 0; r <= K; r++) *data_band_at(ab, kl, ku, row, mu - (size_t)K + (size_t)r) = ders[q * w + r];
    s->coef[row++] = 0.0;
  }
  for (int r = 0; r <= K; r++) *data_band_at(ab, kl, ku, row, mu - (size_t)K + (size_t)r) = ders[r];
  s->coef[row++] = v[n - 1];
  return data_spline_solve(s, nc, kl, ku, ab, out);
}

int data_gcvspl(const double *t, const double *y, const double *w, size_t n, int m,
                DataGcvMode mode, double val, DataSpline **out, DataGcvInfo *info) {
  *out = NULL;
  if (info) memset(info, 0, sizeof *info);
  if (m < 1 || m > MMAX || n < 2 || n < (size_t)m + 1) return HL_ERR_INPUT;
  for (size_t i = 0; i < n; i++)
    if (!isfinite(t[i]) || !isfinite(y[i]) || (i && !(t[i] > t[i - 1])) || (w && !(w[i] > 0)))
      return HL_ERR_INPUT;
  if (mode == DATA_GCV_INTERP || (mode == DATA_GCV_GIVEN_P && val == 0.0)) {
    if (info) info->dof = (double)n;
    return natural_interp(t, y, n, m, out);
  }
  if ((mode == DATA_GCV_GIVEN_P && !(val > 0)) ||
      (mode == DATA_GCV_DOF && !(val > m && val < (double)n)))
    return HL_ERR_INPUT;
  Gcv G;
  memset(&G, 0, sizeof G);
  G.n = n;
  G.N = n - (size_t)m;
  G.m = m;
  G.w = w;
  size_t W = (size_t)m + 1, N = G.N;
  double *mem = hl_malloc((6 * N * W + 2 * N + n) * sizeof(double));
  if (!mem) return HL_ERR_NOMEM;
  memset(mem, 0, (6 * N * W + 2 * N + n) * sizeof(double));
  G.D = mem;
  G.E = G.D + N * W;
  G.F = G.E + N * W;
  G.L = G.F + N * W;
  G.S = G.L + N * W;
  G.Dg = G.S + 2 * N * W;
  G.g = G.Dg + N;
  G.s = G.g + N;
  int st = build_DE(&G, t);
  double p = val, rss = 0, trIA = 0;
  if (st) goto done;
  double pref = G.trE / G.trF; /* balances the two terms of M */
  if (mode == DATA_GCV_GCV || mode == DATA_GCV_DOF) {
    /* search r = log10(p / pref) */
    double lo = -12, hi = 10;
    if (mode == DATA_GCV_DOF) { /* dof = n - tr(I-A) decreases with p: bisection */
      for (int it = 0; it < 80; it++) {
        double mid = 0.5 * (lo + hi);
        if ((st = solve_p(&G, y, pref * pow(10, mid), &rss, &trIA))) goto done;
        if ((double)n - trIA > val) lo = mid;
        else hi = mid;
      }
      p = pref * pow(10, 0.5 * (lo + hi));
    } else {
      int ng = 45, best = 0;
      double vals[45];
      for (int i = 0; i < ng; i++) {
        double r = lo + (hi - lo) * i / (ng - 1);
        if ((st = solve_p(&G, y, pref * pow(10, r), &rss, &trIA))) goto done;
        vals[i] = gcv_value(n, rss, trIA);
        if (vals[i] < vals[best]) best = i;
      }
      double a = lo + (hi - lo) * (best > 0 ? best - 1 : 0) / (ng - 1);
      double b = lo + (hi - lo) * (best < ng - 1 ? best + 1 : ng - 1) / (ng - 1);
      const double gr = 0.6180339887498949;
      double c = b - gr * (b - a), d = a + gr * (b - a), fc, fd;
      if ((st = solve_p(&G, y, pref * pow(10, c), &rss, &trIA))) goto done;
      fc = gcv_value(n, rss, trIA);
      if ((st = solve_p(&G, y, pref * pow(10, d), &rss, &trIA))) goto done;
      fd = gcv_value(n, rss, trIA);
      for (int it = 0; it < 60 && b - a > 1e-6; it++) {
        if (fc < fd) {
          b = d;
          d = c;
          fd = fc;
          c = b - gr * (b - a);
          if ((st = solve_p(&G, y, pref * pow(10, c), &rss, &trIA))) goto done;
          fc = gcv_value(n, rss, trIA);
        } else {
          a = c;
          c = d;
          fc = fd;
          d = a + gr * (b - a);
          if ((st = solve_p(&G, y, pref * pow(10, d), &rss, &trIA))) goto done;
          fd = gcv_value(n, rss, trIA);
        }
      }
      p = pref * pow(10, 0.5 * (a + b));
    }
  }
  if ((st = solve_p(&G, y, p, &rss, &trIA))) goto done;
  if (info) {
    info->p = p;
    info->rss = rss;
    info->dof = (double)n - trIA;
    info->gcv = gcv_value(n, rss, trIA);
  }
  st = natural_interp(t, G.s, n, m, out);
done:
  hl_free(mem);
  return st;
}
