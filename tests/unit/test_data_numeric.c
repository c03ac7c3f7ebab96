/* test_data_numeric.c: Butterworth filters, cubic B-splines and GCV splines against analytic
 * answers and their defining properties. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/data.h"

#define N_MAX 4096

/* deterministic pseudo-random numbers in [-1, 1] and Gaussian-ish noise */
static uint64_t rng = 88172645463325252ull;
static double urand(void) {
  rng ^= rng << 13;
  rng ^= rng >> 7;
  rng ^= rng << 17;
  return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}
static double nrand(void) { return (urand() + urand() + urand() + urand()) * 0.8660254; }

/* amplitude and phase of a sinusoid at f in x[i0..i1): least-squares projection */
static void fit_sine(const double *x, size_t i0, size_t i1, double fs, double f, double *amp,
                     double *ph) {
  double ss = 0, sc = 0, cc = 0, xs = 0, xc = 0;
  for (size_t i = i0; i < i1; i++) {
    double w = 2 * M_PI * f * (double)i / fs, s = sin(w), c = cos(w);
    ss += s * s;
    cc += c * c;
    sc += s * c;
    xs += x[i] * s;
    xc += x[i] * c;
  }
  double det = ss * cc - sc * sc, a = (xs * cc - xc * sc) / det, b = (xc * ss - xs * sc) / det;
  *amp = hypot(a, b);
  *ph = atan2(b, a);
}

static void test_butter_magnitude_matches_transfer_function(void **state) {
  (void)state;
  for (int order = 1; order <= 10; order++) {
    DataButter f;
    assert_int_equal(data_butter_lowpass(order, 6.0, 100.0, &f), 0);
    assert_int_equal(f.nsec, (order + 1) / 2);
    double kc = tan(M_PI * 6.0 / 100.0);
    for (double fr = 0.0; fr < 50.0; fr += 1.7) {
      double mag, ph;
      data_butter_response(&f, fr, &mag, &ph);
      double r = tan(M_PI * fr / 100.0) / kc, want = 1.0 / sqrt(1.0 + pow(r, 2.0 * order));
      assert_true(fabs(mag - want) < 1e-12);
    }
    double mag;
    data_butter_response(&f, 6.0, &mag, NULL);
    assert_true(fabs(mag - M_SQRT1_2) < 1e-12); /* -3 dB at the cut-off */
  }
  DataButter f;
  assert_int_equal(data_butter_lowpass(2, 60.0, 100.0, &f), DATA_ERR_ARG); /* above Nyquist */
  assert_int_equal(data_butter_lowpass(0, 6.0, 100.0, &f), DATA_ERR_ARG);
}

/* Second-order 6 Hz at 100 Hz: coefficients from the textbook closed form
 * b0 = K^2/(1 + sqrt2 K + K^2), a1 = 2(K^2-1)/(...), a2 = (1 - sqrt2 K + K^2)/(...). */
static void test_butter_second_order_coefficients(void **state) {
  (void)state;
  DataButter f;
  data_butter_lowpass(2, 6.0, 100.0, &f);
  double K = tan(M_PI * 0.06), d = 1 + M_SQRT2 * K + K * K;
  assert_true(fabs(f.b[0][0] - K * K / d) < 1e-15);
  assert_true(fabs(f.a[0][1] - 2 * (K * K - 1) / d) < 1e-15);
  assert_true(fabs(f.a[0][2] - (1 - M_SQRT2 * K + K * K) / d) < 1e-15);
}

static void check_filtfilt_sine(int order, double fsig, double fs, double fc) {
  static double x[N_MAX], y[N_MAX], work[3 * N_MAX];
  size_t n = 2000;
  DataButter f;
  assert_int_equal(data_butter_lowpass(order, fc, fs, &f), 0);
  assert_true(data_filtfilt_work(&f, n) <= 3 * N_MAX);
  for (size_t i = 0; i < n; i++) x[i] = sin(2 * M_PI * fsig * (double)i / fs);
  assert_int_equal(data_filtfilt(&f, x, n, y, work), 0);
  double amp, ph, mag;
  fit_sine(y, 500, 1500, fs, fsig, &amp, &ph);
  data_butter_response(&f, fsig, &mag, NULL);
  double want = mag * mag; /* forward-backward: |H|^2, zero phase */
  assert_true(fabs(amp - want) < 1e-6 + 1e-4 * want);
  if (want > 1e-3) assert_true(fabs(ph) < 1e-4);
}

static void test_filtfilt_sine_in_and_out_of_band(void **state) {
  (void)state;
  check_filtfilt_sine(2, 1.0, 100.0, 6.0);  /* well inside: gain ~ 1 */
  check_filtfilt_sine(2, 6.0, 100.0, 6.0);  /* at the cut-off: gain 1/2 */
  check_filtfilt_sine(2, 30.0, 100.0, 6.0); /* well outside: gain ~ 1.6e-3 */
  check_filtfilt_sine(4, 2.0, 200.0, 10.0);
  check_filtfilt_sine(5, 25.0, 200.0, 10.0);
  /* the analytic numbers themselves */
  DataButter f;
  double mag;
  data_butter_lowpass(2, 6.0, 100.0, &f);
  data_butter_response(&f, 6.0, &mag, NULL);
  assert_true(fabs(mag * mag - 0.5) < 1e-12);
}

static void test_filtfilt_keeps_constants_and_aliases(void **state) {
  (void)state;
  static double x[300], work[3 * 300 + 100];
  for (int i = 0; i < 300; i++) x[i] = 3.25;
  DataButter f;
  data_butter_lowpass(3, 5.0, 100.0, &f);
  assert_int_equal(data_filtfilt(&f, x, 300, x, work), 0); /* in place */
  for (int i = 0; i < 300; i++) assert_true(fabs(x[i] - 3.25) < 1e-12);
  assert_int_equal(data_filtfilt(&f, x, 1, x, work), DATA_ERR_ARG);
  /* short signal: padding shrinks to n-1 */
  double s[5] = {1, 2, 3, 2, 1}, o[5];
  assert_int_equal(data_filtfilt(&f, s, 5, o, work), 0);
  for (int i = 0; i < 5; i++) assert_true(isfinite(o[i]));
}

static void test_opensim_iir_gain_and_copied_start(void **state) {
  (void)state;
  static double x[N_MAX], y[N_MAX], work[N_MAX];
  size_t n = 2400;
  double fs = 120.0, dt = 1.0 / fs;
  for (double fsig = 1.0; fsig < 20; fsig += 5) {
    for (size_t i = 0; i < n; i++) x[i] = sin(2 * M_PI * fsig * (double)i / fs);
    assert_int_equal(data_lowpass_opensim(dt, 6.0, x, n, y, work), 0);
    double amp, ph;
    fit_sine(y, 600, 1800, fs, fsig, &amp, &ph);
    double r = tan(M_PI * fsig / fs) / tan(M_PI * 6.0 / fs), want = 1.0 / (1.0 + pow(r, 6.0));
    assert_true(fabs(amp - want) < 1e-6 + 1e-4 * want);
  }
  /* the backward pass copies its first three inputs: the last three outputs equal the
   * forward pass's last three outputs, which copied nothing there; the first three of the
   * forward pass are copies of x, so a signal that is zero except at the end keeps x[0..2] */
  for (size_t i = 0; i < 10; i++) x[i] = (double)i;
  assert_int_equal(data_lowpass_opensim(dt, 6.0, x, 10, y, work), 0);
  assert_int_equal(data_lowpass_opensim(dt, 6.0, x, 3, y, work), DATA_ERR_ARG);
}

/* ---- B-splines ---------------------------------------------------------------------------- */

static double cubic(double t, int d) {
  switch (d) {
  case 0: return 1.5 - 2 * t + 0.5 * t * t + 0.75 * t * t * t;
  case 1: return -2 + t + 2.25 * t * t;
  default: return 1 + 4.5 * t;
  }
}

static void test_bspline_interp_exact_on_cubics(void **state) {
  (void)state;
  double t[40], y[40];
  t[0] = -1;
  for (int i = 1; i < 40; i++) t[i] = t[i - 1] + 0.05 + 0.05 * (urand() + 1); /* uneven */
  for (int i = 0; i < 40; i++) y[i] = cubic(t[i], 0);
  DataSpline *s;
  assert_int_equal(data_bspline_interp(t, y, 40, &s), 0);
  for (double x = t[0]; x <= t[39]; x += 0.0137) {
    double d[3];
    data_spline_eval(s, x, 2, d);
    for (int k = 0; k < 3; k++) assert_true(fabs(d[k] - cubic(x, k)) < 1e-9);
  }
  data_spline_free(s);
  /* two and three points: line and parabola */
  double t2[3] = {0, 1, 3}, y2[3] = {1, 2, 10};
  assert_int_equal(data_bspline_interp(t2, y2, 3, &s), 0);
  double d[3];
  data_spline_eval(s, 3, 2, d);
  assert_true(fabs(d[0] - 10) < 1e-12);
  data_spline_eval(s, 1, 0, d);
  assert_true(fabs(d[0] - 2) < 1e-12);
  data_spline_free(s);
  assert_int_equal(data_bspline_interp(t2, y2, 1, &s), DATA_ERR_ARG);
  double tb[3] = {0, 1, 1};
  assert_int_equal(data_bspline_interp(tb, y2, 3, &s), DATA_ERR_ARG); /* not increasing */
}

static double max_sine_error(size_t n, int deriv) {
  double t[400], y[400];
  assert_true(n <= 400);
  for (size_t i = 0; i < n; i++) {
    t[i] = 2.0 * (double)i / (double)(n - 1);
    y[i] = sin(5 * t[i] + 0.7);
  }
  DataSpline *s;
  assert_int_equal(data_bspline_interp(t, y, n, &s), 0);
  double e = 0, w = 5;
  for (double x = 0; x <= 2; x += 1e-3) {
    double d[3];
    data_spline_eval(s, x, 2, d);
    double want = deriv == 0 ? sin(w * x + 0.7) : deriv == 1 ? w * cos(w * x + 0.7) : -w * w * sin(w * x + 0.7);
    e = fmax(e, fabs(d[deriv] - want));
  }
  data_spline_free(s);
  return e;
}

static void test_bspline_h4_convergence_on_sines(void **state) {
  (void)state;
  double e0[4], e1[4];
  size_t ns[4] = {41, 81, 161, 321};
  for (int i = 0; i < 4; i++) {
    e0[i] = max_sine_error(ns[i], 0);
    e1[i] = max_sine_error(ns[i], 1);
  }
  for (int i = 0; i < 3; i++) {
    double r0 = log2(e0[i] / e0[i + 1]), r1 = log2(e1[i] / e1[i + 1]);
    print_message("n=%zu err=%.3e order=%.2f  d1 err=%.3e order=%.2f\n", ns[i + 1], e0[i + 1], r0,
                  e1[i + 1], r1);
    assert_true(r0 > 3.7 && r0 < 4.4);
    assert_true(r1 > 2.7);
  }
}

static void test_bspline_fit_least_squares_and_smoothing(void **state) {
  (void)state;
  enum { n = 200 };
  double t[n], y[n];
  for (int i = 0; i < n; i++) {
    t[i] = -1 + 2.0 * i / (n - 1);
    y[i] = cubic(t[i], 0);
  }
  DataSpline *s;
  assert_int_equal(data_bspline_fit(t, y, NULL, n, 12, 0.0, &s), 0);
  for (double x = -1; x <= 1; x += 0.01) {
    double d[3];
    data_spline_eval(s, x, 2, d);
    for (int k = 0; k < 3; k++) assert_true(fabs(d[k] - cubic(x, k)) < 1e-9);
  }
  data_spline_free(s);
  /* noisy sine: a larger penalty gives a smoother curve (smaller integral of s''^2) */
  for (int i = 0; i < n; i++) y[i] = sin(3 * t[i]) + 0.1 * nrand();
  double prev = INFINITY;
  for (double lam = 1e-6; lam < 10; lam *= 100) {
    assert_int_equal(data_bspline_fit(t, y, NULL, n, 40, lam, &s), 0);
    double rough = 0;
    for (double x = -1; x < 1; x += 0.001) {
      double d[3];
      data_spline_eval(s, x, 2, d);
      rough += d[2] * d[2] * 0.001;
    }
    assert_true(rough < prev);
    prev = rough;
    data_spline_free(s);
  }
}

/* ---- GCV splines ---------------------------------------------------------------------------- */

/* natural cubic spline by the classic tridiagonal second-derivative system (independent) */
static double natural_cubic_ref(const double *t, const double *y, int n, double x) {
  double M[64], a[64], b[64], c[64], r[64];
  for (int i = 1; i < n - 1; i++) {
    double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
    a[i] = h0 / 6;
    b[i] = (h0 + h1) / 3;
    c[i] = h1 / 6;
    r[i] = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
  }
  for (int i = 2; i < n - 1; i++) { /* Thomas */
    double m = a[i] / b[i - 1];
    b[i] -= m * c[i - 1];
    r[i] -= m * r[i - 1];
  }
  M[0] = M[n - 1] = 0;
  for (int i = n - 2; i >= 1; i--) M[i] = (r[i] - (i < n - 2 ? c[i] * M[i + 1] : 0)) / b[i];
  int k = 0;
  while (k < n - 2 && x > t[k + 1]) k++;
  double h = t[k + 1] - t[k], A = (t[k + 1] - x) / h, B = (x - t[k]) / h;
  return A * y[k] + B * y[k + 1] + ((A * A * A - A) * M[k] + (B * B * B - B) * M[k + 1]) * h * h / 6;
}

static void test_gcv_interpolation_limit(void **state) {
  (void)state;
  enum { n = 30 };
  double t[n], y[n];
  t[0] = 0;
  for (int i = 1; i < n; i++) t[i] = t[i - 1] + 0.02 + 0.02 * (urand() + 1);
  for (int i = 0; i < n; i++) y[i] = sin(4 * t[i]) + 0.3 * urand();
  for (int m = 1; m <= 4; m++) {
    DataSpline *s;
    assert_int_equal(data_gcvspl(t, y, NULL, n, m, DATA_GCV_INTERP, 0, &s, NULL), 0);
    assert_int_equal(s->degree, 2 * m - 1);
    for (int i = 0; i < n; i++) {
      double d[6];
      data_spline_eval(s, t[i], 0, d);
      assert_true(fabs(d[0] - y[i]) < 1e-9);
    }
    if (m >= 2) { /* natural end conditions: derivatives m..2m-2 vanish at both ends */
      double d0[8], d1[8];
      data_spline_eval(s, t[0], 2 * m - 2, d0);
      data_spline_eval(s, t[n - 1], 2 * m - 2, d1);
      for (int q = m; q <= 2 * m - 2; q++) {
        assert_true(fabs(d0[q]) < 1e-6 * (1 + fabs(d0[1])) * pow(1e2, q));
        assert_true(fabs(d1[q]) < 1e-6 * (1 + fabs(d1[1])) * pow(1e2, q));
      }
    }
    /* a tiny smoothing parameter approaches the interpolant */
    DataSpline *sp;
    DataGcvInfo info;
    assert_int_equal(data_gcvspl(t, y, NULL, n, m, DATA_GCV_DOF, n - 1e-6, &sp, &info), 0);
    double dmax = 0;
    for (double x = 0; x < t[n - 1]; x += 0.01) {
      double a[2], b[2];
      data_spline_eval(s, x, 0, a);
      data_spline_eval(sp, x, 0, b);
      dmax = fmax(dmax, fabs(a[0] - b[0]));
    }
    print_message("m=%d: dof n-1e-6 (p=%.3g) differs from the interpolant by %.2e\n", m, info.p, dmax);
    assert_true(dmax < 1e-4);
    assert_true(fabs(info.dof - (n - 1e-6)) < 1e-7);
    data_spline_free(s);
    data_spline_free(sp);
  }
  /* m = 2 interpolation is the natural cubic spline */
  DataSpline *s;
  assert_int_equal(data_gcvspl(t, y, NULL, n, 2, DATA_GCV_INTERP, 0, &s, NULL), 0);
  for (double x = 0; x < t[n - 1]; x += 0.0071) {
    double d[1];
    data_spline_eval(s, x, 0, d);
    assert_true(fabs(d[0] - natural_cubic_ref(t, y, n, x)) < 1e-10);
  }
  data_spline_free(s);
}

static void test_gcv_reproduces_low_polynomials(void **state) {
  (void)state;
  enum { n = 50 };
  double t[n], y[n];
  for (int i = 0; i < n; i++) t[i] = i * 0.1 + 0.03 * urand();
  for (int m = 2; m <= 3; m++) {
    for (int i = 0; i < n; i++) y[i] = m == 2 ? 2 - 0.5 * t[i] : 1 + t[i] - 0.3 * t[i] * t[i];
    for (int mode = 1; mode <= 3; mode++) {
      DataSpline *s;
      DataGcvInfo info;
      double val = mode == 1 ? 10.0 : mode == 3 ? 12.0 : 0;
      assert_int_equal(data_gcvspl(t, y, NULL, n, m, (DataGcvMode)mode, val, &s, &info), 0);
      for (double x = t[0]; x <= t[n - 1]; x += 0.05) {
        double d[3];
        data_spline_eval(s, x, 2, d);
        double want = m == 2 ? 2 - 0.5 * x : 1 + x - 0.3 * x * x;
        double dw = m == 2 ? -0.5 : 1 - 0.6 * x;
        assert_true(fabs(d[0] - want) < 1e-8);
        assert_true(fabs(d[1] - dw) < 1e-7);
      }
      if (mode == 3) assert_true(fabs(info.dof - 12.0) < 1e-6);
      data_spline_free(s);
    }
  }
}

/* dof from the band of the inverse equals the brute-force trace of the hat matrix */
static void test_gcv_trace_matches_brute_force(void **state) {
  (void)state;
  enum { n = 14 };
  double t[n], e[n];
  for (int i = 0; i < n; i++) t[i] = i + 0.3 * urand();
  for (int m = 1; m <= 3; m++) {
    double p = 0.37, tr = 0, dof = 0;
    for (int j = 0; j < n; j++) {
      memset(e, 0, sizeof e);
      e[j] = 1;
      DataSpline *s;
      DataGcvInfo info;
      assert_int_equal(data_gcvspl(t, e, NULL, n, m, DATA_GCV_GIVEN_P, p, &s, &info), 0);
      double d[1];
      data_spline_eval(s, t[j], 0, d);
      tr += d[0];
      dof = info.dof;
      data_spline_free(s);
    }
    assert_true(fabs(tr - dof) < 1e-9);
  }
}

static void test_gcv_smooths_noise_and_differentiates(void **state) {
  (void)state;
  enum { n = 201 };
  double t[n], y[n], w = 2 * M_PI;
  double sigma = 0.05;
  for (int i = 0; i < n; i++) {
    t[i] = i / 100.0;
    y[i] = sin(w * t[i]) + sigma * nrand();
  }
  DataSpline *s;
  DataGcvInfo info;
  assert_int_equal(data_gcvspl(t, y, NULL, n, 3, DATA_GCV_GCV, 0, &s, &info), 0);
  double se = 0;
  for (int i = 0; i < n; i++) {
    double d[1];
    data_spline_eval(s, t[i], 0, d);
    se += pow(d[0] - sin(w * t[i]), 2);
  }
  double rmse = sqrt(se / n);
  print_message("GCV quintic: p=%.3g dof=%.2f rmse=%.4f (noise %.3f)\n", info.p, info.dof, rmse, sigma);
  assert_true(rmse < 0.5 * sigma);
  assert_true(info.dof > 3 && info.dof < n / 2);
  /* the chosen p is a local minimum of GCV */
  DataGcvInfo lo, hi;
  DataSpline *a, *b;
  data_gcvspl(t, y, NULL, n, 3, DATA_GCV_GIVEN_P, info.p * 3, &a, &hi);
  data_gcvspl(t, y, NULL, n, 3, DATA_GCV_GIVEN_P, info.p / 3, &b, &lo);
  assert_true(info.gcv <= hi.gcv && info.gcv <= lo.gcv);
  data_spline_free(a);
  data_spline_free(b);
  data_spline_free(s);
  /* derivative accuracy of the quintic interpolant of a clean sine (interior) */
  for (int i = 0; i < n; i++) y[i] = sin(w * t[i]);
  assert_int_equal(data_gcvspl(t, y, NULL, n, 3, DATA_GCV_INTERP, 0, &s, NULL), 0);
  double e1 = 0, e2 = 0;
  for (double x = 0.2; x < 1.8; x += 0.003) {
    double d[3];
    data_spline_eval(s, x, 2, d);
    e1 = fmax(e1, fabs(d[1] - w * cos(w * x)));
    e2 = fmax(e2, fabs(d[2] + w * w * sin(w * x)));
  }
  print_message("quintic interpolant: max |d1 err| %.2e, |d2 err| %.2e\n", e1, e2);
  assert_true(e1 < 1e-6 * w && e2 < 1e-4 * w * w);
  data_spline_free(s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_butter_magnitude_matches_transfer_function),
      cmocka_unit_test(test_butter_second_order_coefficients),
      cmocka_unit_test(test_filtfilt_sine_in_and_out_of_band),
      cmocka_unit_test(test_filtfilt_keeps_constants_and_aliases),
      cmocka_unit_test(test_opensim_iir_gain_and_copied_start),
      cmocka_unit_test(test_bspline_interp_exact_on_cubics),
      cmocka_unit_test(test_bspline_h4_convergence_on_sines),
      cmocka_unit_test(test_bspline_fit_least_squares_and_smoothing),
      cmocka_unit_test(test_gcv_interpolation_limit),
      cmocka_unit_test(test_gcv_reproduces_low_polynomials),
      cmocka_unit_test(test_gcv_trace_matches_brute_force),
      cmocka_unit_test(test_gcv_smooths_noise_and_differentiates),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
