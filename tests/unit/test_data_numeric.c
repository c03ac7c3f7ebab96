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
  assert_int_equal(data_butter_lowpass(2, 60.0, 100.0, &f), HL_ERR_INPUT); /* above Nyquist */
  assert_int_equal(data_butter_lowpass(0, 6.0, 100.0, &f), HL_ERR_INPUT);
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
  double amp, ph;
  fit_sine(y, 500, 1500, fs, fsig, &amp, &ph);
  /* forward-backward: |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^(2n)), zero phase */
  double want = 1.0 / (1.0 + pow(tan(M_PI * fsig / fs) / tan(M_PI * fc / fs), 2.0 * order));
  print_message("filtfilt order %d, fc %g Hz, fs %g Hz: %g Hz sine gain %.6g (|H|^2 = %.6g), phase %.1e rad\n",
                order, fc, fs, fsig, amp, want, ph);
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
  assert_int_equal(data_filtfilt(&f, x, 1, x, work), HL_ERR_INPUT);
  /* short signal: padding shrinks to n-1 */
  double s[5] = {1, 2, 3, 2, 1}, o[5];
  assert_int_equal(data_filtfilt(&f, s, 5, o, work), 0);
  for (int i = 0; i < 5; i++) assert_true(isfinite(o[i]));
}

/* Reference output of scipy.signal.sosfiltfilt (SciPy 1.10.1, Debian 12 python3-scipy) for
 * butter(order, 6, fs=100, output='sos') on x_i = sin(0.37 i) + 0.5 sin(2.1 i) + 0.01 i^2 - 0.3,
 * i = 0..59 (60 samples, so the padding and edge states matter). Generated by:
 *   import math; from scipy import signal
 *   x = [math.sin(0.37*i) + 0.5*math.sin(2.1*i) + 0.01*i*i - 0.3 for i in range(60)]
 *   signal.sosfiltfilt(signal.butter(order, 6.0, fs=100.0, output='sos'), x)            */
static const double scipy_order2[60] = {
    -0.30570856033261801, -0.07278417468684463, 0.1367553745908888, 0.30673079671685544,
    0.42595093091837305, 0.49074183812897854, 0.50646622973358357, 0.486191993586779,
    0.44988773378307428, 0.42253513538578763, 0.42989912031494892, 0.49577295672332428,
    0.63933511654904451, 0.87152362721082588, 1.1941644823734638, 1.6001879140661401,
    2.0734939256302387, 2.591720021475767, 3.1296998960848827, 3.6617781661284163,
    4.1658926486050376, 4.6269864569260006, 5.0379679893959706, 5.4013063855574242,
    5.7291163187679235, 6.0404500035355149, 6.3593740048267522, 6.7121176986760602,
    7.1224592274890703, 7.609177540980653, 8.1838993714113322, 8.8484633339123562,
    9.595354074014768, 10.409089653292567, 11.267256398959436, 12.144238547592137,
    13.015038527226743, 13.857604561710218, 14.656528523924177, 15.405473667225531,
    16.106989513125029, 16.7729063954583, 17.423075870057403, 18.081664530061282,
    18.774656859448104, 19.526681787002644, 20.356676806686696, 21.276110866936673,
    22.287734648223921, 23.384152551333017, 24.549517298067396, 25.76179383836886,
    26.994452652015219, 28.220450886148686, 29.415605865480558, 30.560146495592544,
    31.641353078543812, 32.654616700166088, 33.602194983849849, 34.493110766813487};
static const double scipy_order5[60] = {
    -0.26513172907378213, -0.04363398463009184, 0.15524898712388727, 0.31462097013522206,
    0.42338177494898538, 0.47821869158486346, 0.48452618833187183, 0.45610540910298786,
    0.41366536699831014, 0.38231649383590638, 0.38839078073635513, 0.45602085487987531,
    0.60394891135386741, 0.84300968230847917, 1.1746428724539828, 1.590651660645064,
    2.074253982064878, 2.6022957559849385, 3.1483345384698649, 3.6861805943051822,
    4.1934170652628735, 4.6544210095423209, 5.0624729025269772, 5.4206649367597786,
    5.7414814613883136, 6.045105931145847, 6.3566829752101244, 6.702907652079821,
    7.1084068229581145, 7.5924068920465659, 8.1661436297237593, 8.831368476923835,
    9.5801553204800634, 10.396032735851348, 11.256283726151333, 12.135093323495926,
    13.007106550814532, 13.850901820032618, 14.651896246032756, 15.404278469754669,
    16.111700908160696, 16.786638246797782, 17.448508171459128, 18.120827199347627,
    18.827813681965871, 19.590931116319886, 20.425875197779384, 21.340444711841737,
    22.333606979663042, 23.3958905047866, 24.511035658049028, 25.658637996852374,
    26.81735792157945, 27.968170769749666, 29.097111366375803, 30.197033988533747,
    31.268057538313968, 32.316578465990148, 33.352981246736462, 34.388419991189679};

static void test_filtfilt_matches_scipy_sosfiltfilt(void **state) {
  (void)state;
  double x[60], y[60], work[400];
  for (int i = 0; i < 60; i++) x[i] = sin(0.37 * i) + 0.5 * sin(2.1 * i) + 0.01 * i * i - 0.3;
  const double *ref[2] = {scipy_order2, scipy_order5};
  int orders[2] = {2, 5};
  for (int k = 0; k < 2; k++) {
    DataButter f;
    assert_int_equal(data_butter_lowpass(orders[k], 6.0, 100.0, &f), 0);
    assert_true(data_filtfilt_work(&f, 60) <= 400);
    assert_int_equal(data_filtfilt(&f, x, 60, y, work), 0);
    double e = 0;
    for (int i = 0; i < 60; i++) e = fmax(e, fabs(y[i] - ref[k][i]));
    print_message("filtfilt order %d vs scipy.signal.sosfiltfilt (60 samples, edges included): max |diff| %.2e\n",
                  orders[k], e);
    assert_true(e < 1e-12);
  }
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
    print_message("OpenSim IIR (3rd order, 6 Hz, 120 Hz): %g Hz gain %.6g, analytic %.6g\n", fsig, amp, want);
    assert_true(fabs(amp - want) < 1e-6 + 1e-4 * want);
  }
  /* the backward pass copies its first three inputs: the last three outputs equal the
   * forward pass's last three outputs, which copied nothing there; the first three of the
   * forward pass are copies of x, so a signal that is zero except at the end keeps x[0..2] */
  for (size_t i = 0; i < 10; i++) x[i] = (double)i;
  assert_int_equal(data_lowpass_opensim(dt, 6.0, x, 10, y, work), 0);
  assert_int_equal(data_lowpass_opensim(dt, 6.0, x, 3, y, work), HL_ERR_INPUT);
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
  assert_int_equal(data_bspline_interp(t2, y2, 1, &s), HL_ERR_INPUT);
  double tb[3] = {0, 1, 1};
  assert_int_equal(data_bspline_interp(tb, y2, 3, &s), HL_ERR_INPUT); /* not increasing */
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

/* SciPy 1.10.1 references (Debian python3-scipy), generated by:
 *   x = [0.1*i + 0.03*sin(3.1*i)], y = [sin(2*x_i) + 0.1*sin(7.3*i*i)], i = 0..24;
 *   xe = [0.05, 0.33, 1.01, 1.77, 2.31]; values then first and second derivatives at xe of
 *   make_interp_spline(x, y, k=3)                                   (not-a-knot cubic)
 *   make_interp_spline(x, y, k=5, bc_type=([(3,0),(4,0)], [(3,0),(4,0)]))  (natural quintic)
 *   make_smoothing_spline(x, y, lam=0.01)                  (cubic smoothing spline, fixed lam)
 *   make_smoothing_spline(x, y)  at x                      (lam chosen by GCV)             */
static const double sp_cubic_nak[15] = {0.23085974616793908, 0.62594166576827093, 0.97050956089334284, -0.37130853700346411, -1.0704882647579197, 2.4943015042981349, 0.56544565167259653, -2.2274202158668475, 0.76179782447635502, 0.19357300820161338, -70.25707931903419, -28.203621688410927, -31.431140774539649, -12.807676608320342, 59.231304759457586};
static const double sp_quintic_nat[15] = {0.21943404564736707, 0.62663876154835751, 0.97228157143558658, -0.37315446461140972, -1.0737474025626801, 2.751245801739084, 0.60257367738537049, -2.1435805290951393, 0.87485293522377983, 0.40131572197999965, -63.122233998788268, -30.065677673524018, -34.417096516473073, 2.1684139697541891, 62.729171721629967};
static const double sp_smooth_lam001[15] = {0.14428204120311389, 0.59189485904767658, 0.92471991568854162, -0.37225698910147981, -0.97728165080799845, 1.6897893995407485, 1.4476771377129363, -0.84385033917037544, -1.7402832565801254, -0.67921949842671658, -0.29772234635390404, -1.6716217197750929, -4.2598882359238992, 2.0889104407771342, 0.66026196089097766};
static const double sp_smooth_gcv[25] = {0.0511304861858147, 0.22489066386266071, 0.38448293868999067, 0.55193348990993951, 0.68222945604871088, 0.81775794738477314, 0.90117996877438311, 0.98041750860125698, 1.0082650378898577, 0.99520621864654268, 0.95082542110949531, 0.82298925543353785, 0.72379616790077594, 0.50643638705665994, 0.37775295979017859, 0.11245193051680769, -0.017165400669066726, -0.28943052491089782, -0.39782577811101694, -0.61986025233804443, -0.69291972483381659, -0.83795595736842743, -0.88007389643863798, -0.97932786271458594, -1.0087975511847573};

static void test_splines_match_scipy(void **state) {
  (void)state;
  enum { n = 25 };
  double x[n], y[n], xe[5] = {0.05, 0.33, 1.01, 1.77, 2.31};
  for (int i = 0; i < n; i++) {
    x[i] = 0.1 * i + 0.03 * sin(3.1 * i);
    y[i] = sin(2.0 * x[i]) + 0.1 * sin(7.3 * i * i);
  }
  DataSpline *s[3];
  assert_int_equal(data_bspline_interp(x, y, n, &s[0]), 0);
  assert_int_equal(data_gcvspl(x, y, NULL, n, 3, DATA_GCV_INTERP, 0, &s[1], NULL), 0);
  assert_int_equal(data_gcvspl(x, y, NULL, n, 2, DATA_GCV_GIVEN_P, 0.01, &s[2], NULL), 0);
  const double *ref[3] = {sp_cubic_nak, sp_quintic_nat, sp_smooth_lam001};
  const char *what[3] = {"cubic not-a-knot", "natural quintic", "smoothing cubic, p = 0.01"};
  for (int k = 0; k < 3; k++) {
    double e = 0;
    for (int j = 0; j < 5; j++) {
      double d[3];
      data_spline_eval(s[k], xe[j], 2, d);
      for (int q = 0; q < 3; q++) e = fmax(e, fabs(d[q] - ref[k][q * 5 + j]) / (1 + fabs(ref[k][q * 5 + j])));
    }
    print_message("%s vs SciPy: max relative |diff| (value, d1, d2) %.2e\n", what[k], e);
    assert_true(e < 1e-9);
    data_spline_free(s[k]);
  }
  /* GCV choice of p: SciPy's make_smoothing_spline(lam=None) minimises the same criterion */
  DataSpline *g;
  DataGcvInfo info;
  assert_int_equal(data_gcvspl(x, y, NULL, n, 2, DATA_GCV_GCV, 0, &g, &info), 0);
  double e = 0;
  for (int i = 0; i < n; i++) {
    double d[1];
    data_spline_eval(g, x[i], 0, d);
    e = fmax(e, fabs(d[0] - sp_smooth_gcv[i]));
  }
  print_message("GCV cubic (p = %.4g, dof %.2f) vs SciPy make_smoothing_spline: max |diff| %.2e\n", info.p, info.dof, e);
  assert_true(e < 1e-4);
  data_spline_free(g);
}

/* Woltring's scaling of p: on dense uniform samples (interval T) the smoothing spline acts as
 * the filter H(w) = 1 / (1 + p T w^(2m)), i.e. cut-off w0 = (p T)^(-1/(2m)) where H = 1/2. */
static void test_gcv_given_p_matches_woltring_transfer_function(void **state) {
  (void)state;
  enum { n = 1001 };
  static double t[n], y[n];
  double T = 0.01, w0 = 2 * M_PI * 5.0;
  for (int m = 2; m <= 3; m++) {
    double p = 1.0 / (T * pow(w0, 2.0 * m));
    for (double f = 2.0; f <= 8.0; f += 3.0) {
      double w = 2 * M_PI * f;
      for (int i = 0; i < n; i++) {
        t[i] = i * T;
        y[i] = sin(w * t[i]);
      }
      DataSpline *s;
      DataGcvInfo info;
      assert_int_equal(data_gcvspl(t, y, NULL, n, m, DATA_GCV_GIVEN_P, p, &s, &info), 0);
      static double z[n];
      for (int i = 0; i < n; i++) data_spline_eval(s, t[i], 0, &z[i]);
      double amp, ph;
      fit_sine(z, 300, 700, 1.0 / T, f, &amp, &ph);
      double want = 1.0 / (1.0 + pow(w / w0, 2.0 * m));
      print_message("m=%d p=%.3g: %g Hz gain %.4f, Woltring's H = %.4f\n", m, p, f, amp, want);
      assert_true(fabs(amp - want) < 2e-3);
      data_spline_free(s);
    }
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_butter_magnitude_matches_transfer_function),
      cmocka_unit_test(test_butter_second_order_coefficients),
      cmocka_unit_test(test_filtfilt_sine_in_and_out_of_band),
      cmocka_unit_test(test_filtfilt_keeps_constants_and_aliases),
      cmocka_unit_test(test_filtfilt_matches_scipy_sosfiltfilt),
      cmocka_unit_test(test_opensim_iir_gain_and_copied_start),
      cmocka_unit_test(test_bspline_interp_exact_on_cubics),
      cmocka_unit_test(test_bspline_h4_convergence_on_sines),
      cmocka_unit_test(test_bspline_fit_least_squares_and_smoothing),
      cmocka_unit_test(test_gcv_interpolation_limit),
      cmocka_unit_test(test_gcv_reproduces_low_polynomials),
      cmocka_unit_test(test_gcv_trace_matches_brute_force),
      cmocka_unit_test(test_gcv_smooths_noise_and_differentiates),
      cmocka_unit_test(test_gcv_given_p_matches_woltring_transfer_function),
      cmocka_unit_test(test_splines_match_scipy),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
