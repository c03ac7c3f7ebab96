/* ocp_radau.c: Legendre-Gauss-Radau collocation points and coefficients, computed. */
#include <math.h>

#include "hypoload/ocp.h"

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
  if (d < 1 || d > OCP_MAX_DEGREE) return -1;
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
