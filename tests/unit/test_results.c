/* test_results.c: the results module: analyses on analytic signals, results.json round trip
 * and malformed files, the .sto writer, allocation failures. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "hypoload/data.h"
#include "hypoload/results.h"

#define PI 3.14159265358979323846

static void fill_sin(double *t, double *x, size_t n, double t0, double t1, double amp, double freq) {
  for (size_t i = 0; i < n; i++) {
    t[i] = t0 + (t1 - t0) * (double)i / (double)(n - 1);
    x[i] = amp * sin(2 * PI * freq * t[i]);
  }
}

static void test_results_peak_impulse_of_half_sine(void **state) {
  (void)state;
  enum { N = 2001 };
  double t[N], x[N];
  fill_sin(t, x, N, 0, 1, 3, 0.5); /* 3 sin(pi t) on [0, 1]: peak 3, integral 6/pi */
  ResultsPeakImpulse pi;
  assert_int_equal(results_peak_impulse(t, x, N, 0, 1, &pi), HL_OK);
  assert_true(fabs(pi.peak - 3) < 1e-6);
  /* trapezoid error of sin: (b-a) h^2/12 max|f''| = 1/12 * 2.5e-7 * 3 pi^2 */
  assert_true(fabs(pi.impulse - 6 / PI) < 1e-6);
}

static void test_results_peak_is_signed(void **state) {
  (void)state;
  enum { N = 1001 };
  double t[N], x[N];
  fill_sin(t, x, N, 0, 1, 1, 1); /* sin(2 pi t) on [0,1]; scale the negative lobe */
  for (size_t i = 0; i < N; i++)
    if (x[i] < 0) x[i] *= 2;
  ResultsPeakImpulse pi;
  assert_int_equal(results_peak_impulse(t, x, N, 0, 1, &pi), HL_OK);
  assert_true(fabs(pi.peak + 2) < 1e-4); /* -2 at t = 0.75 */
  assert_true(fabs(pi.impulse - (1 / PI - 2 / PI)) < 1e-5);
  /* |x| integral: 1/pi + 2/pi */
  assert_true(fabs(results_abs_integral(t, x, N, 0, 1) - 3 / PI) < 1e-5);
}

static void test_results_window_interpolates_its_ends(void **state) {
  (void)state;
  double t[] = {0, 1, 2, 3}, x[] = {0, 1, 2, 3}; /* x = t: trapezoids are exact */
  ResultsPeakImpulse pi;
  assert_int_equal(results_peak_impulse(t, x, 4, 0.25, 2.5, &pi), HL_OK);
  assert_true(fabs(pi.impulse - (2.5 * 2.5 - 0.25 * 0.25) / 2) < 1e-14);
  assert_true(fabs(pi.peak - 2.5) < 1e-14);
  /* a window beyond the data is clipped to it; an empty one is an error */
  assert_int_equal(results_peak_impulse(t, x, 4, -1, 5, &pi), HL_OK);
  assert_true(fabs(pi.impulse - 4.5) < 1e-14);
  assert_int_equal(results_peak_impulse(t, x, 4, 2, 2, &pi), HL_ERR_INPUT);
  assert_int_equal(results_peak_impulse(t, x, 1, 0, 1, &pi), HL_ERR_INPUT);
  /* zero crossing inside a segment: |x| of a line from -1 to 1 is two triangles */
  double y[] = {-1, 1};
  assert_true(fabs(results_abs_integral(t, y, 2, 0, 1) - 0.5) < 1e-15);
}

/* Vertical GRF of hopping: peak sin(pi (t - td)/contact) during each contact, zero in flight.
 * Per cycle: peak = peak, impulse = 2 peak contact / pi. */
static void hop_grf(double *t, double *x, size_t n, double T, double cycle, double contact,
                    double peak, double t0) {
  for (size_t i = 0; i < n; i++) {
    t[i] = T * (double)i / (double)(n - 1);
    double u = fmod(t[i] - t0 + 10 * cycle, cycle);
    x[i] = u < contact ? peak * sin(PI * u / contact) : 0;
  }
}

static void test_results_cycles_between_touchdowns(void **state) {
  (void)state;
  enum { N = 4001 };
  double t[N], x[N];
  hop_grf(t, x, N, 2.0, 0.5, 0.3, 2.7, 0.1);
  double td[] = {0.1, 0.6, 1.1, 1.6};
  ResultsPeakImpulse c[3];
  assert_int_equal(results_cycles(t, x, N, td, 4, c), HL_OK);
  for (int i = 0; i < 3; i++) {
    assert_true(fabs(c[i].peak - 2.7) < 1e-5);
    assert_true(fabs(c[i].impulse - 2 * 2.7 * 0.3 / PI) < 1e-5);
  }
}

static void test_results_stat_mean_and_sample_sd(void **state) {
  (void)state;
  double x[] = {1, 2, NAN, 3, 4};
  ResultsStat s = results_stat(x, 5);
  assert_int_equal(s.n, 4);
  assert_true(fabs(s.mean - 2.5) < 1e-15);
  assert_true(fabs(s.sd - sqrt(5.0 / 3.0)) < 1e-15);
  s = results_stat(x, 1);
  assert_true(s.n == 1 && s.mean == 1 && s.sd == 0);
  s = results_stat(x, 0);
  assert_true(s.n == 0 && isnan(s.mean) && isnan(s.sd));
  double big[] = {1e9 + 1, 1e9 + 2, 1e9 + 3};
  s = results_stat(big, 3);
  assert_true(fabs(s.sd - 1) < 1e-9);
}

static void test_results_reserve_rule(void **state) {
  (void)state;
  ResultsReserve r = {"hip", 4.9, 20, 0, 0};
  results_reserve_check(&r);
  assert_true(r.limit == 5 && r.pass);
  r.peak_reserve = 5.1;
  results_reserve_check(&r);
  assert_false(r.pass);
  r.peak_njm = 120; /* 10 % = 12 N*m > 5 */
  results_reserve_check(&r);
  assert_true(fabs(r.limit - 12) < 1e-12 && r.pass);
  r.peak_reserve = -12.5; /* magnitude counts */
  results_reserve_check(&r);
  assert_false(r.pass);
}

static void test_results_rmse_and_thresholds(void **state) {
  (void)state;
  double a[] = {1, 2, 3, 4}, b[] = {1.5, 1.5, 3.5, 2.5};
  double rmse, mx;
  results_rmse(a, b, 4, &rmse, &mx);
  assert_true(fabs(rmse - sqrt((0.25 * 3 + 2.25) / 4)) < 1e-15);
  assert_true(fabs(mx - 1.5) < 1e-15);
  assert_true(results_tracking_threshold("rotation") == 5.0);
  assert_true(results_tracking_threshold("translation") == 0.02);
  assert_true(isnan(results_tracking_threshold("nonsense")));
  assert_true(fabs(results_to_bw(9.81 * 70, 70) - 1) < 1e-15);
  assert_true(fabs(results_per_kg(140, 70) - 2) < 1e-15);
}

static void test_results_series_cycle_resamples(void **state) {
  (void)state;
  Results *r = results_new("s");
  ResultsJob *j = results_job_add(r, "s1", "1g", "t1", "data");
  double t[] = {0, 1, 2}, x[] = {0, 10, 40};
  const char *nm[] = {"x"};
  assert_int_equal(results_series_set(r, j, 3, t, 1, nm, NULL, NULL, x), HL_OK);
  double out[5];
  assert_int_equal(results_series_cycle(&j->series, 0, 0.5, 1.5, 5, out), HL_OK);
  double want[] = {5, 7.5, 10, 17.5, 25};
  for (int i = 0; i < 5; i++) assert_true(fabs(out[i] - want[i]) < 1e-12);
  double tb[] = {0, 1, 1};
  assert_int_equal(results_series_set(r, j, 3, tb, 1, nm, NULL, NULL, x), HL_ERR_INPUT);
  results_free(r);
}

/* A study of two conditions x two trials with analytic series. */
static const char *const joints[] = {"hip", "knee", "ankle"};
static const char *const muscles[] = {"RF", "VL", "VI", "VM"};

static void add_job(Results *r, const char *cond, double g, const char *trial, double scale, int kept) {
  enum { N = 801 };
  static double t[N], data[N * 9];
  const char *names[] = {"vertical", "hip", "knee", "ankle", "knee", "RF", "VL", "VI", "VM"};
  const char *groups[] = {"grf", "moment", "moment", "moment", "jrf", "quad", "quad", "quad", "quad"};
  const char *units[] = {"BW", "N*m", "N*m", "N*m", "BW", "N", "N", "N", "N"};
  double T = 1.0, contact = 0.3, cycle = 0.5;
  hop_grf(t, data, N, T, cycle, contact, 2 * g * scale, 0.1);
  for (size_t i = 0; i < N; i++) {
    double u = (t[i] - 0.1) / cycle;
    data[1 * N + i] = -50 * scale * sin(2 * PI * u); /* hip: negative first lobe */
    data[2 * N + i] = 100 * scale * sin(PI * u) * sin(PI * u);
    data[3 * N + i] = 80 * scale;                  /* constant: impulse = 80 * 0.5 */
    data[4 * N + i] = 3 * data[i];                 /* knee JRF = 3 x GRF */
    for (int m = 0; m < 4; m++) data[(5 + m) * N + i] = 100.0 * (m + 1) * scale * data[i];
  }
  ResultsJob *j = results_job_add(r, "s01", cond, trial, "data");
  assert_non_null(j);
  j->status = RESULTS_JOB_CONVERGED;
  j->kept = kept;
  j->ipopt_status = 0;
  j->ipopt_message = results_strdup(r, "Solve_Succeeded");
  j->iterations = 123;
  j->cost = 1.25 * scale;
  j->body_mass = 80;
  j->t0 = 0.1;
  j->t1 = 0.6;
  ResultsTerm terms[] = {{"effort", 1.0}, {"track_q", 0.25 * scale}};
  assert_int_equal(results_terms_set(r, j, terms, 2), 0);
  double td[] = {0.1, 0.6};
  assert_int_equal(results_touchdowns_set(r, j, td, 2), 0);
  ResultsTracking tr[] = {{"knee_angle_r", "rotation", "deg", 1.5, 3.0, NAN, 0},
                          {"pelvis_ty", "translation", "m", 0.03, 0.05, NAN, 0}};
  assert_int_equal(results_tracking_set(r, j, tr, 2), 0);
  ResultsReserve rv[] = {{"hip_flexion_r", 3, 50, 0, 0}, {"knee_angle_r", 11, 100, 0, 0}};
  assert_int_equal(results_reserves_set(r, j, rv, 2), 0);
  assert_int_equal(results_series_set(r, j, N, t, 9, names, groups, units, data), 0);
  HlError err;
  assert_int_equal(results_analyse_job(r, j, &err), HL_OK);
}

static Results *make_study(void) {
  Results *r = results_new("synthetic");
  assert_non_null(r);
  assert_int_equal(results_set_joints(r, joints, 3), 0);
  assert_int_equal(results_set_muscles(r, muscles, 4), 0);
  results_condition_get(r, "0.17g", 0.17);
  results_condition_get(r, "1g", 1.0);
  add_job(r, "0.17g", 0.17, "hop1", 1.0, 1);
  add_job(r, "0.17g", 0.17, "hop2", 1.2, 1);
  add_job(r, "0.17g", 0.17, "hop2", 9.0, 0); /* the other guess: not kept, not summarised */
  add_job(r, "1g", 1.0, "hop1", 1.0, 1);
  add_job(r, "1g", 1.0, "hop2", 0.9, 1);
  assert_int_equal(results_summarise(r), 0);
  ResultsCondition *c = results_condition_get(r, "1g", 1.0);
  c->has_prescription = 1;
  c->rx = (AdaptPrescription){5, 252.5, 10.25, 0.079, 0.5, 7, 3, 21, 252, 500.0, 1, 1.0337, ADAPT_OK};
  return r;
}

static void test_results_analyse_job_on_analytic_series(void **state) {
  (void)state;
  Results *r = make_study();
  const ResultsJob *j = &r->jobs[1]; /* scale 1.2, 0.17 g */
  double pk = 2 * 0.17 * 1.2;
  assert_int_equal(j->ncycles, 1);
  assert_true(fabs(j->grf.peak - pk) < 1e-4);
  assert_true(fabs(j->grf.impulse - 2 * pk * 0.3 / PI) < 1e-4);
  assert_true(fabs(j->joints[0].njm.peak - (-50 * 1.2 / 80)) < 1e-4); /* hip, signed */
  assert_true(fabs(j->joints[0].njm.impulse) < 1e-9);                /* one full sine period */
  assert_true(fabs(j->joints[0].njm_impulse_abs - 0.5 * 2 / PI * 50 * 1.2 / 80) < 1e-4);
  assert_true(fabs(j->joints[1].njm.impulse - 100 * 1.2 * 0.25 / 80) < 1e-5); /* mean sin^2 = 1/2 */
  assert_true(fabs(j->joints[2].njm.impulse - 80 * 1.2 * 0.5 / 80) < 1e-12);
  assert_true(fabs(j->joints[2].njm_impulse_raw - 80 * 1.2 * 0.5) < 1e-10);
  assert_true(fabs(j->joints[1].jrf.peak - 3 * pk) < 1e-4);
  assert_true(isnan(j->joints[0].jrf.peak)); /* no hip JRF column */
  assert_true(fabs(j->quads[4].peak - 1000 * 1.2 * pk) < 1e-2); /* sum of 100, 200, 300, 400 x GRF */
  assert_true(!j->tracking_pass && !j->tracking[1].pass && j->tracking[0].pass);
  assert_true(j->tracking[0].threshold == 5.0);
  assert_true(!j->reserves_pass && j->reserves[0].pass && !j->reserves[1].pass);
  /* condition 0.17g: the kept jobs, scales 1 and 1.2 */
  const ResultsCondition *c = &r->conditions[0];
  assert_string_equal(c->name, "0.17g");
  assert_int_equal(c->njobs, 2);
  assert_int_equal(c->grf_peak.n, 2);
  double p1 = 2 * 0.17, p2 = 2 * 0.17 * 1.2;
  assert_true(fabs(c->grf_peak.mean - (p1 + p2) / 2) < 1e-4);
  assert_true(fabs(c->grf_peak.sd - fabs(p2 - p1) / sqrt(2)) < 1e-4);
  results_free(r);
}

static void test_results_select_kept_lowest_cost_guess(void **state) {
  (void)state;
  Results *r = results_new("k");
  const char *g[] = {"data", "zero", "data", "zero", "data", "zero"};
  const char *t[] = {"h1", "h1", "h2", "h2", "h3", "h3"};
  double cost[] = {2.0, 1.5, 1.0, 0.5, 3.0, NAN};
  ResultsJobStatus st[] = {RESULTS_JOB_CONVERGED, RESULTS_JOB_CONVERGED, RESULTS_JOB_CONVERGED,
                           RESULTS_JOB_FAILED, RESULTS_JOB_CONVERGED, RESULTS_JOB_CONVERGED};
  for (int i = 0; i < 6; i++) {
    ResultsJob *j = results_job_add(r, "s", "1g", t[i], g[i]);
    j->status = st[i];
    j->cost = cost[i];
    j->kept = 1;
  }
  ResultsJob *x = results_job_add(r, "s", "1g", "h4", "data"); /* no converged guess */
  x->status = RESULTS_JOB_FAILED;
  results_select_kept(r);
  int want[] = {0, 1, 1, 0, 1, 0, 0};
  for (int i = 0; i < 7; i++) assert_int_equal(r->jobs[i].kept, want[i]);
  results_free(r);
}

static char *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  assert_non_null(f);
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *b = malloc((size_t)len + 1);
  assert_int_equal(fread(b, 1, (size_t)len, f), (size_t)len);
  b[len] = 0;
  fclose(f);
  *n = (size_t)len;
  return b;
}

static void tmpname(char *buf, size_t n, const char *stem) {
  snprintf(buf, n, "/tmp/test_results_%ld_%s", (long)getpid(), stem);
}

static void test_results_json_round_trip_is_exact(void **state) {
  (void)state;
  Results *r = make_study();
  r->jobs[2].status = RESULTS_JOB_FAILED;
  r->jobs[2].message = results_strdup(r, "max violation 3.2e-2 in \"hill_equilibrium[17]\"\n\ttab");
  r->jobs[0].cost = INFINITY;
  r->conditions[1].rx.reps_sd = INFINITY;
  r->jobs[4].marker_errors = (ResultsMarkerErrors){1, 95, 12, 0.00425, 0.0191, results_strdup(r, "R.Acromium"), 0.683};
  char p1[256], p2[256];
  tmpname(p1, sizeof p1, "a.json");
  tmpname(p2, sizeof p2, "b.json");
  HlError err;
  assert_int_equal(results_write_json(r, p1, &err), HL_OK);
  Results *q = NULL;
  int st = results_read_json(p1, &q, &err);
  if (st) fprintf(stderr, "%s\n", err.msg);
  assert_int_equal(st, HL_OK);
  assert_int_equal(results_write_json(q, p2, &err), HL_OK);
  size_t n1, n2;
  char *a = slurp(p1, &n1), *b = slurp(p2, &n2);
  assert_int_equal(n1, n2);
  assert_memory_equal(a, b, n1);
  /* a few fields, exactly */
  assert_int_equal(q->njobs, 5);
  assert_int_equal(q->nconditions, 2);
  assert_true(isinf(q->jobs[0].cost));
  assert_string_equal(q->jobs[2].message, r->jobs[2].message);
  assert_int_equal(q->jobs[2].status, RESULTS_JOB_FAILED);
  assert_true(q->jobs[1].grf.impulse == r->jobs[1].grf.impulse);
  assert_true(q->jobs[3].series.data[5 * 801 + 77] == r->jobs[3].series.data[5 * 801 + 77]);
  assert_true(q->conditions[1].has_prescription && !q->conditions[0].has_prescription);
  assert_true(isinf(q->conditions[1].rx.reps_sd) && q->conditions[1].rx.sets_per_session == 7);
  assert_true(isnan(q->jobs[0].joints[0].jrf.peak));
  assert_string_equal(q->muscle_names[3], "VM");
  /* the marker errors of a trial from motion capture; absent elsewhere */
  assert_true(q->jobs[4].marker_errors.present && !q->jobs[3].marker_errors.present);
  assert_true(q->jobs[4].marker_errors.frames == 95 && q->jobs[4].marker_errors.markers == 12);
  assert_true(q->jobs[4].marker_errors.rms == 0.00425 && q->jobs[4].marker_errors.max == 0.0191);
  assert_string_equal(q->jobs[4].marker_errors.max_marker, "R.Acromium");
  assert_non_null(strstr(a, "\"marker_errors\""));
  assert_null(strstr(strstr(a, "\"marker_errors\"") + 1, "\"marker_errors\""));
  assert_true(q->conditions[0].quad_peak[4].mean == r->conditions[0].quad_peak[4].mean);
  /* keys appear in the documented order */
  const char *order[] = {"\"format\"", "\"schema_version\"", "\"study\"", "\"hypoload_version\"",
                         "\"joints\"", "\"muscles\"", "\"adaptation\"", "\"conditions\"", "\"jobs\""};
  const char *at = a;
  for (size_t i = 0; i < sizeof order / sizeof order[0]; i++) {
    const char *f = strstr(at, order[i]);
    assert_non_null(f);
    at = f;
  }
  free(a);
  free(b);
  remove(p1);
  remove(p2);
  results_free(q);
  results_free(r);
}

static void test_results_write_is_atomic(void **state) {
  (void)state;
  Results *r = make_study();
  HlError err;
  /* a directory that does not exist: the error names the file; nothing is left behind */
  assert_int_equal(results_write_json(r, "/nonexistent-dir/results.json", &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "/nonexistent-dir/results.json"));
  /* an existing good file survives a failed write to it (rename never happened) */
  char p[256];
  tmpname(p, sizeof p, "atomic.json");
  assert_int_equal(results_write_json(r, p, &err), HL_OK);
  size_t n0;
  char *before = slurp(p, &n0);
  /* the temporary cannot grow past 16 bytes (even as root): the write must fail */
  struct rlimit old, small;
  assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
  small = (struct rlimit){16, old.rlim_max};
  void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
  int wst = results_write_json(r, p, &err);
  setrlimit(RLIMIT_FSIZE, &old);
  signal(SIGXFSZ, prev);
  assert_int_equal(wst, HL_ERR_IO);
  size_t n1;
  char *after = slurp(p, &n1);
  assert_int_equal(n0, n1);
  assert_memory_equal(before, after, n0);
  free(before);
  free(after);
  remove(p);
  results_free(r);
}

typedef struct {
  const char *text;
  const char *msg; /* expected substring */
} Bad;

static void test_results_malformed_files_give_located_errors(void **state) {
  (void)state;
  const char *head = "{\"format\": \"hypoload-results\", \"schema_version\": 1,\n";
  Bad bad[] = {
      {"", "1:1: unexpected end of file"},
      {"[1, 2]", "the top level: expected an object"},
      {"{\"format\": \"other\"}", "not a hypoload results file"},
      {"{\"format\": \"hypoload-results\", \"schema_version\": 7}", "\"schema_version\": expected 1, found 7"},
      {"{\"format\": \"hypoload-results\", \"schema_version\": 1,, }", "1:52: expected a key string"},
      {"{\"format\": \"hypoload-results\" \"x\": 1}", "expected ',' or '}'"},
      {"{\"format\": \"hypoload-results\", \"schema_version\": 1} trailing", "unexpected text after the end"},
      {"{\"format\": \"hypoload-re", "unterminated string"},
      {"{\"a\": 01}", "1:8: expected ',' or '}'"},
      {"{\"a\": 1.}", "malformed number"},
      {"{\"a\": -}", "malformed number"},
      {"{\"a\": \"\\q\"}", "unknown escape"},
      {"{\"a\": \"\\u12\"}", "4 hex digits"},
      {"{\"a\": tru}", "unexpected character 't'"},
      {"{\"a\": [1, 2}", "expected ',' or ']' (to close the array opened at line 1, column 7)"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    Results *r = (Results *)1;
    HlError err = {0};
    int st = results_parse_json("f.json", bad[i].text, strlen(bad[i].text), &r, &err);
    if (st != HL_ERR_SYNTAX || !strstr(err.msg, bad[i].msg))
      fail_msg("case %zu: status %d, message \"%s\", expected \"%s\"", i, st, err.msg, bad[i].msg);
    assert_null(r);
    assert_true(strncmp(err.msg, "f.json:", 7) == 0);
  }
  /* errors in the mapping name the line of the offending value */
  char buf[2048];
  const char *body[] = {
      "\"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"exploded\"}]}",
      "\"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"status\": \"converged\"}]}",
      "\"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\",\n \"status\": \"converged\", \"cost\": \"cheap\"}]}",
      "\"joints\": [\"hip\"], \"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"converged\", \"joints\": [{\"joint\": \"elbow\"}]}]}",
      "\"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"converged\", \"series\": {\"time\": [0, 1], \"columns\": [{\"name\": \"x\", \"values\": [1]}]}}]}",
      "\"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"converged\", \"series\": {\"time\": [0, 1, 1]}}]}",
      "\"conditions\": [{\"name\": \"a\"}, {\"name\": \"a\"}]}",
      "\"joints\": [1]}",
      "\"conditions\": [{\"name\": \"a\", \"prescription\": {\"status\": \"ADAPT_MAYBE\"}}]}",
      "\"jobs\": [{\"subject\": \"s\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"converged\", \"ipopt\": {\"iterations\": 1.5}}]}",
  };
  const char *want[] = {
      "2:83: \"status\": expected \"converged\", \"failed\" or \"not_run\", found \"exploded\"",
      "\"guess\": missing",
      "3:33: \"cost\": expected a number",
      "joint \"elbow\" is not declared",
      "series column \"x\": expected 2 values",
      "\"time\": expected strictly increasing",
      "condition \"a\" appears twice",
      "joints: expected a string, found a number",
      "unknown adaptation status \"ADAPT_MAYBE\"",
      "\"iterations\": expected an integer",
  };
  for (size_t i = 0; i < sizeof body / sizeof body[0]; i++) {
    snprintf(buf, sizeof buf, "%s%s", head, body[i]);
    Results *r = NULL;
    HlError err = {0};
    int st = results_parse_json("f.json", buf, strlen(buf), &r, &err);
    if (st != HL_ERR_SYNTAX || !strstr(err.msg, want[i]))
      fail_msg("mapping case %zu: status %d, message \"%s\", expected \"%s\"", i, st, err.msg, want[i]);
    assert_null(r);
  }
  HlError err;
  Results *r = NULL;
  assert_int_equal(results_read_json("/nonexistent/results.json", &r, &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "/nonexistent/results.json: cannot open"));
}

static void test_results_minimal_file_reads(void **state) {
  (void)state;
  const char *s = "\xEF\xBB\xBF{\"format\": \"hypoload-results\", \"schema_version\": 1, \"future_key\": [1, {\"x\": null}],"
                  "\"jobs\": [{\"subject\": \"s\\u00e9\", \"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"not_run\"}]}";
  Results *r = NULL;
  HlError err;
  assert_int_equal(results_parse_json("m.json", s, strlen(s), &r, &err), HL_OK);
  assert_int_equal(r->njobs, 1);
  assert_string_equal(r->jobs[0].subject, "s\xC3\xA9");
  assert_true(isnan(r->jobs[0].cost));
  assert_int_equal(r->jobs[0].status, RESULTS_JOB_NOT_RUN);
  results_free(r);
}

static void test_results_parse_survives_allocation_failures(void **state) {
  (void)state;
  Results *r = make_study();
  char p[256];
  tmpname(p, sizeof p, "oom.json");
  HlError err;
  assert_int_equal(results_write_json(r, p, &err), 0);
  results_free(r);
  /* a small file, so that the sweep is short */
  Results *small = results_new("small");
  results_set_joints(small, joints, 3);
  results_set_muscles(small, muscles, 4);
  ResultsJob *j = results_job_add(small, "s", "1g", "t", "g");
  double t[] = {0, 1}, x[] = {1, 2};
  const char *nm[] = {"hip"}, *gr[] = {"moment"};
  results_series_set(small, j, 2, t, 1, nm, gr, NULL, x);
  results_condition_get(small, "1g", 1);
  assert_int_equal(results_write_json(small, p, &err), 0);
  results_free(small);
  size_t n;
  char *text = slurp(p, &n);
  int done = 0;
  for (long k = 1; k < 400 && !done; k++) {
    Results *q = NULL;
    hl_alloc_fail_at(k);
    int st = results_parse_json("oom.json", text, n, &q, &err);
    hl_alloc_fail_at(0);
    if (st == HL_OK) { done = 1; results_free(q); break; }
    assert_int_equal(st, HL_ERR_NOMEM);
    assert_null(q);
  }
  assert_true(done);
  /* every truncation and a byte flip every 3 bytes: a clean error or a valid file, never a crash */
  for (size_t cut = 0; cut < n; cut++) {
    Results *q = NULL;
    int st = results_parse_json("cut.json", text, cut, &q, &err);
    if (cut + 1 < n) { /* only dropping the final newline leaves a complete document */
      assert_int_equal(st, HL_ERR_SYNTAX);
      assert_null(q);
      assert_true(strncmp(err.msg, "cut.json:", 9) == 0);
    }
    results_free(q);
  }
  char *copy = malloc(n);
  for (size_t i = 0; i < n; i += 3) {
    static const char flips[] = "{}[]\",:0-e.\x01\xff";
    memcpy(copy, text, n);
    copy[i] = flips[i % (sizeof flips - 1)];
    Results *q = NULL;
    int st = results_parse_json("flip.json", copy, n, &q, &err);
    assert_true(st == HL_OK || (st == HL_ERR_SYNTAX && strncmp(err.msg, "flip.json:", 10) == 0));
    results_free(q);
  }
  free(copy);
  free(text);
  remove(p);
}

static void test_results_sto_reads_back(void **state) {
  (void)state;
  Results *r = results_new("s");
  ResultsJob *j = results_job_add(r, "s1", "1g", "hop1", "data");
  double t[] = {0, 0.01, 0.02}, x[] = {0.1, 0.2, 0.3, 5, 6, 7};
  const char *nm[] = {"knee_angle_r", "RF"}, *gr[] = {"angle", "quad"}, *un[] = {"rad", "N"};
  assert_int_equal(results_series_set(r, j, 3, t, 2, nm, gr, un, x), 0);
  char p[256];
  tmpname(p, sizeof p, "trial.sto");
  HlError err;
  assert_int_equal(results_write_sto(j, p, &err), HL_OK);
  DataTable *tab = NULL;
  HlError de;
  assert_int_equal(data_table_read(p, NULL, &tab, &de), 0);
  assert_int_equal(tab->nrows, 3);
  assert_int_equal(tab->ncols, 2);
  assert_string_equal(tab->names[0], "angle.knee_angle_r");
  assert_int_equal(tab->in_degrees, 0); /* radians: no column is mistaken for an angle */
  assert_true(fabs(data_table_col(tab, 0)[2] - 0.3) < 1e-6);
  assert_true(fabs(data_table_col(tab, 1)[1] - 6) < 1e-6);
  data_table_free(tab);
  remove(p);
  ResultsJob *e = results_job_add(r, "s1", "1g", "empty", "data");
  assert_int_equal(results_write_sto(e, p, &err), HL_ERR_INPUT);
  results_free(r);
}

/* The traffic light (results_check_light) from the checks, one reason at a time, and the checks
 * through results.json (exact) and the .sto header. */
static void test_results_check_light_and_its_reasons(void **state) {
  (void)state;
  Results *r = results_new("c");
  ResultsJob *j = results_job_add(r, "s1", "1g", "hop1", "data");
  j->status = RESULTS_JOB_CONVERGED;
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_int_equal(j->check.light, RESULTS_LIGHT_NONE); /* not checked: no light */
  j->check.done = 1;
  j->check.max_residual = 1e-3;
  ResultsFinding integ[] = {{"knee_angle_r", "rad", 3, 1, 0.5, 0.5, 1e-9, 0}, {"a_vasmed_r", "", 3, 1, 0.5, 0.5, 1e-4, 0}};
  ResultsFinding rows[] = {{"hill vasmed_r", "path", 4, 1, 0.52, 0.52, 5e-5, 0}};
  ResultsFinding phys[] = {{"a_recfem_r", "lower", -1, 30, 0.1, 0.6, 0, 0}};
  assert_int_equal(results_findings_set(r, &j->check.integ, &j->check.ninteg, integ, 2), 0);
  assert_int_equal(results_findings_set(r, &j->check.rows, &j->check.nrows, rows, 1), 0);
  assert_int_equal(results_findings_set(r, &j->check.bounds, &j->check.nbounds, phys, 1), 0);
  j->check.bounds_total = 1;
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_int_equal(j->check.light, RESULTS_LIGHT_PASS); /* a muscle at rest is no warning */
  assert_string_equal(j->check.reason, "all checks pass");
  /* an assumption's bound: a warning naming it */
  ResultsFinding res[] = {{"res_hip_flexion_r", "upper", -1, 4, 0.31, 0.36, 50, 1}, phys[0]};
  assert_int_equal(results_findings_set(r, &j->check.bounds, &j->check.nbounds, res, 2), 0);
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_int_equal(j->check.light, RESULTS_LIGHT_WARNING);
  assert_non_null(strstr(j->check.reason, "res_hip_flexion_r upper 50 (4 points, 0.310-0.360 s)"));
  /* a mesh change over 5 %: a warning that says by how much */
  ResultsFinding mesh[] = {{"knee JRF peak", "", -1, 100, 3.0, 3.2, 0.0667, 0}};
  assert_int_equal(results_findings_set(r, &j->check.mesh, &j->check.nmesh, mesh, 1), 0);
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_non_null(strstr(j->check.reason, "knee JRF peak changes by 6.7 % on the 100-interval mesh (tolerance 5 %)"));
  /* a row far over the solver's tolerance, or a re-integration off by degrees: failure */
  j->check.rows[0].value = 0.05;
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_int_equal(j->check.light, RESULTS_LIGHT_FAILURE);
  assert_true(strstr(j->check.reason, "constraint hill vasmed_r (interval 4) violated by 0.05 (limit 0.01)") == j->check.reason);
  j->check.rows[0].value = 1e-6;
  j->check.integ[0].value = 2 * M_PI / 180; /* 2 deg */
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_int_equal(j->check.light, RESULTS_LIGHT_FAILURE);
  assert_non_null(strstr(j->check.reason, "re-integrated knee_angle_r off the collocated state by 2 (limit 1 deg)"));
  j->check.integ[0].value = 1e-9;
  j->status = RESULTS_JOB_FAILED;
  assert_int_equal(results_check_light(r, j), HL_OK);
  assert_int_equal(j->check.light, RESULTS_LIGHT_FAILURE);
  assert_non_null(strstr(j->check.reason, "the solver did not converge"));
  j->status = RESULTS_JOB_CONVERGED;
  assert_int_equal(results_check_light(r, j), HL_OK);
  /* results.json: the checks come back and write back byte for byte */
  double t[] = {0, 0.01, 0.02}, x[] = {0.1, 0.2, 0.3};
  const char *nm[] = {"knee"}, *gr[] = {"angle"}, *un[] = {"rad"};
  assert_int_equal(results_series_set(r, j, 3, t, 1, nm, gr, un, x), 0);
  char p1[256], p2[256];
  tmpname(p1, sizeof p1, "chk_a.json");
  tmpname(p2, sizeof p2, "chk_b.json");
  HlError err;
  assert_int_equal(results_write_json(r, p1, &err), HL_OK);
  Results *q = NULL;
  assert_int_equal(results_read_json(p1, &q, &err), HL_OK);
  assert_int_equal(results_write_json(q, p2, &err), HL_OK);
  size_t n1, n2;
  char *a = slurp(p1, &n1), *b = slurp(p2, &n2);
  assert_int_equal(n1, n2);
  assert_memory_equal(a, b, n1);
  const ResultsChecks *qc = &q->jobs[0].check;
  assert_true(qc->done && qc->light == RESULTS_LIGHT_WARNING);
  assert_string_equal(qc->reason, j->check.reason);
  assert_int_equal(qc->nbounds, 2);
  assert_string_equal(qc->bounds[0].name, "res_hip_flexion_r");
  assert_true(qc->bounds[0].warn && qc->bounds[0].count == 4 && qc->bounds[0].value == 50);
  assert_true(qc->mesh[0].value == 0.0667 && qc->mesh[0].count == 100);
  assert_true(qc->integ[1].value == 1e-4 && qc->rows[0].interval == 4);
  free(a), free(b);
  results_free(q);
  /* a bad light is a located error */
  const char *bad = "{\"format\": \"hypoload-results\", \"schema_version\": 1, \"jobs\": [{\"subject\": \"s\", "
                    "\"condition\": \"c\", \"trial\": \"t\", \"guess\": \"g\", \"status\": \"converged\",\n"
                    "\"checks\": {\"light\": \"amber\"}}]}";
  assert_true(results_parse_json("bad.json", bad, strlen(bad), &q, &err) < 0);
  assert_non_null(strstr(err.msg, "amber"));
  assert_non_null(strstr(err.msg, "bad.json:2:"));
  /* the .sto header says the light and the reason */
  tmpname(p1, sizeof p1, "chk.sto");
  assert_int_equal(results_write_sto(j, p1, &err), HL_OK);
  DataTable *tab = NULL;
  HlError de;
  assert_int_equal(data_table_read(p1, NULL, &tab, &de), 0);
  int found = 0;
  for (size_t i = 0; i < tab->nkeys; i++) {
    if (!strcmp(tab->keys[i], "hypoload_check")) found++, assert_string_equal(tab->values[i], "warning");
    if (!strcmp(tab->keys[i], "hypoload_check_reason")) found++, assert_string_equal(tab->values[i], j->check.reason);
  }
  assert_int_equal(found, 2);
  assert_int_equal(tab->nrows, 3);
  data_table_free(tab);
  remove(p1), remove(p2);
  tmpname(p1, sizeof p1, "chk_a.json");
  remove(p1);
  /* the summary counts the kept jobs with warnings */
  j->kept = 1;
  assert_int_equal(results_summarise(r), 0);
  assert_int_equal(r->conditions[0].nwarnings, 1);
  assert_int_equal(r->conditions[0].nfailures, 0);
  results_free(r);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_results_peak_impulse_of_half_sine),
      cmocka_unit_test(test_results_peak_is_signed),
      cmocka_unit_test(test_results_window_interpolates_its_ends),
      cmocka_unit_test(test_results_cycles_between_touchdowns),
      cmocka_unit_test(test_results_stat_mean_and_sample_sd),
      cmocka_unit_test(test_results_reserve_rule),
      cmocka_unit_test(test_results_rmse_and_thresholds),
      cmocka_unit_test(test_results_series_cycle_resamples),
      cmocka_unit_test(test_results_analyse_job_on_analytic_series),
      cmocka_unit_test(test_results_select_kept_lowest_cost_guess),
      cmocka_unit_test(test_results_json_round_trip_is_exact),
      cmocka_unit_test(test_results_write_is_atomic),
      cmocka_unit_test(test_results_malformed_files_give_located_errors),
      cmocka_unit_test(test_results_minimal_file_reads),
      cmocka_unit_test(test_results_parse_survives_allocation_failures),
      cmocka_unit_test(test_results_sto_reads_back),
      cmocka_unit_test(test_results_check_light_and_its_reasons),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
