/* data_filter.c: Butterworth low-pass design (second-order sections), zero-lag filtering, and
 * OpenSim's forward-backward 3rd-order IIR. */
#include <math.h>
#include <string.h>

#include "data_impl.h"

/* Bilinear transform with pre-warping K = tan(pi fc / fs) of the normalised analogue prototype
 * H(s) = prod_k 1/(s^2 + 2 sin(theta_k) s + 1) [* 1/(s+1) for odd order],
 * theta_k = (2k-1) pi / (2 order): s = (1/K) (1 - z^-1)/(1 + z^-1). */
int data_butter_lowpass(int order, double fc, double fs, DataButter *f) {
  if (order < 1 || order > DATA_BUTTER_MAX_ORDER || !(fs > 0) || !(fc > 0) || !(fc < 0.5 * fs))
    return HL_ERR_INPUT;
  memset(f, 0, sizeof *f);
  f->order = order;
  f->fc = fc;
  f->fs = fs;
  double K = tan(M_PI * fc / fs), K2 = K * K;
  int ns = 0;
  for (int k = 1; k <= order / 2; k++) {
    double a = 2.0 * sin((2.0 * k - 1.0) * M_PI / (2.0 * order));
    double a0 = 1.0 + a * K + K2;
    f->b[ns][0] = K2 / a0;
    f->b[ns][1] = 2.0 * K2 / a0;
    f->b[ns][2] = K2 / a0;
    f->a[ns][0] = 1.0;
    f->a[ns][1] = (2.0 * K2 - 2.0) / a0;
    f->a[ns][2] = (1.0 - a * K + K2) / a0;
    ns++;
  }
  if (order % 2) {
    double a0 = 1.0 + K;
    f->b[ns][0] = K / a0;
    f->b[ns][1] = K / a0;
    f->b[ns][2] = 0.0;
    f->a[ns][0] = 1.0;
    f->a[ns][1] = (K - 1.0) / a0;
    f->a[ns][2] = 0.0;
    ns++;
  }
  f->nsec = ns;
  return 0;
}

void data_butter_response(const DataButter *f, double freq, double *mag, double *phase) {
  double w = 2.0 * M_PI * freq / f->fs;
  double c1 = cos(w), s1 = -sin(w), c2 = cos(2 * w), s2 = -sin(2 * w); /* z^-1, z^-2 */
  double re = 1.0, im = 0.0;
  for (int k = 0; k < f->nsec; k++) {
    double nr = f->b[k][0] + f->b[k][1] * c1 + f->b[k][2] * c2;
    double ni = f->b[k][1] * s1 + f->b[k][2] * s2;
    double dr = 1.0 + f->a[k][1] * c1 + f->a[k][2] * c2;
    double di = f->a[k][1] * s1 + f->a[k][2] * s2;
    double d2 = dr * dr + di * di;
    double hr = (nr * dr + ni * di) / d2, hi = (ni * dr - nr * di) / d2;
    double r2 = re * hr - im * hi;
    im = re * hi + im * hr;
    re = r2;
  }
  if (mag) *mag = hypot(re, im);
  if (phase) *phase = atan2(im, re);
}

/* Transposed direct form II per section; the state (z1, z2) starts at the steady state of a
 * constant input x0: section gain g = (b0+b1+b2)/(1+a1+a2), z1 = (g - b0) u, z2 = (b2 - a2 g) u
 * with u the section's (constant) input. */
void data_butter_pass(const DataButter *f, const double *x, size_t n, double *y) {
  double z1[DATA_BUTTER_MAX_ORDER / 2 + 1], z2[DATA_BUTTER_MAX_ORDER / 2 + 1];
  double u = n ? x[0] : 0.0;
  for (int k = 0; k < f->nsec; k++) {
    const double *b = f->b[k], *a = f->a[k];
    double g = (b[0] + b[1] + b[2]) / (1.0 + a[1] + a[2]);
    z1[k] = (g - b[0]) * u;
    z2[k] = (b[2] - a[2] * g) * u;
    u *= g;
  }
  for (size_t i = 0; i < n; i++) {
    double v = x[i];
    for (int k = 0; k < f->nsec; k++) {
      const double *b = f->b[k], *a = f->a[k];
      double out = b[0] * v + z1[k];
      z1[k] = b[1] * v - a[1] * out + z2[k];
      z2[k] = b[2] * v - a[2] * out;
      v = out;
    }
    y[i] = v;
  }
}

static size_t padlen_for(const DataButter *f, size_t n) {
  size_t p = 3 * (size_t)(f->order + 1);
  return n > 1 && p > n - 1 ? n - 1 : p;
}

size_t data_filtfilt_work(const DataButter *f, size_t n) { return 2 * (n + 2 * padlen_for(f, n)); }

int data_filtfilt(const DataButter *f, const double *x, size_t n, double *y, double *work) {
  if (n < 2) return HL_ERR_INPUT;
  size_t p = padlen_for(f, n), m = n + 2 * p;
  double *e = work, *g = work + m;
  for (size_t i = 0; i < p; i++) {
    e[i] = 2.0 * x[0] - x[p - i];
    e[p + n + i] = 2.0 * x[n - 1] - x[n - 2 - i];
  }
  memcpy(e + p, x, n * sizeof *x);
  data_butter_pass(f, e, m, g);
  for (size_t i = 0; i < m / 2; i++) { /* reverse */
    double t = g[i];
    g[i] = g[m - 1 - i];
    g[m - 1 - i] = t;
  }
  data_butter_pass(f, g, m, e);
  for (size_t i = 0; i < n; i++) y[i] = e[m - 1 - p - i];
  return 0;
}

/* One direct-form pass of H(z) = B(z)/A(z) of order 3 whose first three outputs copy the
 * input, as OpenSim's Signal::LowpassIIR does. */
static void iir3_pass(const double *B, const double *A, const double *x, size_t n, double *y) {
  for (size_t i = 0; i < 3 && i < n; i++) y[i] = x[i];
  for (size_t i = 3; i < n; i++)
    y[i] = B[0] * x[i] + B[1] * x[i - 1] + B[2] * x[i - 2] + B[3] * x[i - 3] - A[1] * y[i - 1] -
           A[2] * y[i - 2] - A[3] * y[i - 3];
}

int data_lowpass_opensim(double dt, double fc, const double *x, size_t n, double *y,
                         double *work) {
  if (n < 4 || !(dt > 0) || !(fc > 0)) return HL_ERR_INPUT;
  double fs = 1.0 / dt;
  if (fc >= 0.5 * fs) fc = 0.49 * fs; /* OpenSim clamps the same way */
  DataButter f;
  int st = data_butter_lowpass(3, fc, fs, &f);
  if (st) return st;
  /* expand the second-order and first-order sections into cubic polynomials */
  const double *b2 = f.b[0], *a2 = f.a[0], *b1 = f.b[1], *a1 = f.a[1];
  double B[4] = {b2[0] * b1[0], b2[0] * b1[1] + b2[1] * b1[0], b2[1] * b1[1] + b2[2] * b1[0],
                 b2[2] * b1[1]};
  double A[4] = {1.0, a2[1] + a1[1], a2[1] * a1[1] + a2[2], a2[2] * a1[1]};
  iir3_pass(B, A, x, n, work);
  for (size_t i = 0; i < n / 2; i++) {
    double t = work[i];
    work[i] = work[n - 1 - i];
    work[n - 1 - i] = t;
  }
  iir3_pass(B, A, work, n, y);
  for (size_t i = 0; i < n / 2; i++) {
    double t = y[i];
    y[i] = y[n - 1 - i];
    y[n - 1 - i] = t;
  }
  return 0;
}
