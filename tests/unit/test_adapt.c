/* test_adapt.c: the adaptation law, its CVODES integration with root finding, and prescriptions. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/adapt.h"
#include "hypoload/report.h"
#include "hypoload/arena.h"

#define REL(a, b) (fabs((a) - (b)) / fabs((double)(b)))

static double ct[4001], cf[4001];

/* constant force f over one repetition of length len */
static AdaptCurve constant_curve(double f, double len) {
  ct[0] = 0, ct[1] = len;
  cf[0] = cf[1] = f;
  return (AdaptCurve){ct, cf, 2};
}

static void test_adapt_linear_growth_with_delta_zero(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  p.delta = 0;
  p.tau = 100;
  AdaptCurve c = constant_curve(0.7, 1.0); /* dc/dt = (0.7 - 0.2)/100 = 0.005 per s */
  double reps;
  HlError err = {0};
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_OK);
  assert_true(fabs(reps - 0.0337 / 0.005) < 1e-7); /* 6.74 repetitions */
  /* session by session: c grows by 0.005 per repetition, linearly */
  double cs[4];
  AdaptSchedule s = {.reps_per_session = 2, .max_sessions = 4, .session_interval = 100, .c_session = cs};
  AdaptRun run;
  assert_int_equal(adapt_simulate(&p, &c, &s, &run, &err), ADAPT_OK);
  for (int k = 0; k < 4; k++) assert_true(fabs(cs[k] - (1 + 0.01 * (k + 1))) < 1e-10);
  assert_true(fabs(run.t_final - 302) < 1e-9); /* 3 intervals of 100 s + the last session's 2 s */
  /* sets of one repetition with 10 s of relaxed rest between them: same growth, longer time */
  s.reps_per_set = 1;
  s.set_rest = 10;
  assert_int_equal(adapt_simulate(&p, &c, &s, &run, &err), ADAPT_OK);
  for (int k = 0; k < 4; k++) assert_true(fabs(cs[k] - (1 + 0.01 * (k + 1))) < 1e-10);
  assert_true(fabs(run.t_final - 312) < 1e-9);
  s.set_rest = 99; /* 2 reps + 99 s > 100 s between sessions */
  assert_int_equal(adapt_simulate(&p, &c, &s, &run, &err), ADAPT_BAD_INPUT);
  assert_non_null(strstr(err.msg, "longer than"));
}

static void test_adapt_below_threshold_gives_no_growth(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  AdaptCurve c = constant_curve(0.15, 1.0);
  double reps;
  HlError err = {0};
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_NO_STIMULUS);
  assert_true(isinf(reps));
  assert_non_null(strstr(err.msg, "never exceeds the threshold"));
  AdaptSchedule s = {.reps_per_session = 50, .max_sessions = 3, .session_interval = 1000};
  AdaptRun run;
  assert_int_equal(adapt_simulate(&p, &c, &s, &run, &err), ADAPT_OK);
  assert_true(run.c_final == 1.0);
  /* exactly at the threshold: still nothing */
  c = constant_curve(0.2, 1.0);
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_NO_STIMULUS);
  /* a condition of such hops has no prescription, and says so */
  AdaptPrescription rx;
  assert_int_equal(adapt_prescribe(&p, &c, 1, &rx, NULL, &err), ADAPT_NO_STIMULUS);
  assert_int_equal(rx.sets_per_session, -1);
  char line[300];
  adapt_feasibility_line(&p, &rx, line, sizeof line);
  assert_non_null(strstr(line, "Not feasible"));
}

static void test_adapt_saturation_stops_growth_at_cmax(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  p.c_max = 1.2;
  p.tau = 10;
  AdaptCurve c = constant_curve(1.2, 1.0); /* excess 1 */
  HlError err = {0};
  double deltas[] = {0, 0.5, 2};
  for (int i = 0; i < 3; i++) {
    p.delta = deltas[i];
    AdaptSchedule s = {.reps_per_session = 20, .max_sessions = 5, .session_interval = 100};
    AdaptRun run;
    assert_int_equal(adapt_simulate(&p, &c, &s, &run, &err), ADAPT_OK);
    assert_true(run.c_final <= 1.2 + 1e-9);
    /* delta < 1 reaches c_max after a finite stimulus (delta 0: 2 s, delta 0.5: 4 s); 100 s
     * of stimulus brings delta = 2 within (c_max - 1)/(1 + 100/(tau (c_max - 1))) = 0.004 */
    double expect = adapt_wisdom_c(p.tau, p.delta, p.c_max, 100);
    assert_true(fabs(run.c_final - expect) < 1e-6);
    if (deltas[i] < 1) assert_true(fabs(run.c_final - 1.2) < 1e-8);
  }
  /* a target beyond c_max is reported, not integrated forever */
  p.target = 0.25;
  double reps;
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_UNREACHABLE);
  assert_non_null(strstr(err.msg, "c_max"));
}

static void test_adapt_integration_matches_closed_form(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  HlError err = {0};
  double deltas[] = {0, 0.5, 1, 2, 33.5798916775};
  size_t sizes[] = {31, 301};
  for (size_t k = 0; k < 2; k++) {
    AdaptCurve c = adapt_synthetic_hop(ct, cf, sizes[k], 0.6, 0.3, 0.5);
    double S = adapt_curve_stimulus(&c, p.threshold);
    for (int i = 0; i < 5; i++) {
      p.delta = deltas[i];
      p.tau = 40;
      double reps, expect = adapt_wisdom_sigma(p.tau, p.delta, p.c_max, p.target) / S;
      assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_OK);
      assert_true(REL(reps, expect) < 1e-5);
    }
  }
}

static void test_adapt_stimulus_is_exact_for_piecewise_linear(void **state) {
  (void)state;
  /* triangle 0 -> 1 -> 0 over 2 s: (F - 0.2)+ is a triangle of height 0.8 and base 1.6 */
  double t[3] = {0, 1, 2}, f[3] = {0, 1, 0};
  AdaptCurve c = {t, f, 3};
  assert_true(fabs(adapt_curve_stimulus(&c, 0.2) - 0.64) < 1e-15);
  assert_true(fabs(adapt_curve_peak(&c) - 1) < 1e-15);
  /* the reference hop of FORMULATION 8.6: S = 0.0791849575 s (closed form) */
  AdaptCurve h = adapt_synthetic_hop(ct, cf, 4001, 0.7, 0.3, 0.5);
  assert_true(fabs(adapt_curve_stimulus(&h, 0.2) - 0.0791849575) < 1e-7);
}

/* FORMULATION 8.6: paper-anchored tau = 316.3175 s; the 0.45 hop needs 577.04 repetitions,
 * 17 sets per session; the 1 g hop is reached after exactly 252 complete hops. */
static void test_adapt_worked_example(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  HlError err = {0};
  AdaptCurve one_g = adapt_synthetic_hop(ct, cf, 3001, 0.7, 0.3, 0.5);
  double reps;
  assert_int_equal(adapt_reps_to_target(&p, &one_g, &reps, &err), ADAPT_OK);
  assert_true(fabs(reps - 252) < 0.01);
  AdaptSchedule s = {.reps_per_session = 252, .max_sessions = 1, .session_interval = 1000};
  AdaptRun run;
  assert_int_equal(adapt_simulate(&p, &one_g, &s, &run, &err), ADAPT_OK);
  /* tau was anchored on the exact stimulus, so 252 sampled hops land on the target itself */
  assert_true(fabs(run.c_final - 1.0337) < 1e-6);
  s.reps_per_session = 251;
  assert_int_equal(adapt_simulate(&p, &one_g, &s, &run, &err), ADAPT_OK);
  assert_true(run.c_final < 1.0337 - 1e-5);

  AdaptCurve h = adapt_synthetic_hop(ct, cf, 3001, 0.45, 0.3, 0.5);
  AdaptPrescription rx;
  assert_int_equal(adapt_prescribe(&p, &h, 1, &rx, NULL, &err), ADAPT_OK);
  assert_true(fabs(rx.reps_mean - 577.04) < 0.02);
  assert_int_equal(rx.sets_per_session, 17);
  assert_int_equal(rx.sessions, 3);
  assert_int_equal(rx.weekly_sets, 51);
  assert_int_equal(rx.weekly_reps, 612);
  assert_true(rx.c_end >= 1.0337); /* the prescribed week reaches the target */
  assert_true(fabs(rx.session_time - (17 * 12 * 0.5 + 16 * 60)) < 1e-9);
  assert_true(rx.feasible);
}

/* Mean and sample SD over the hops of a condition; the paper's rule ceil(mean / 36). */
static void test_adapt_condition_mean_and_sd(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  static double t[3][301], f[3][301];
  double peaks[3] = {0.5, 0.6, 0.7}, expect[3];
  AdaptCurve hops[3];
  double sig = adapt_wisdom_sigma(p.tau, p.delta, p.c_max, p.target);
  for (int i = 0; i < 3; i++) {
    hops[i] = adapt_synthetic_hop(t[i], f[i], 301, peaks[i], 0.3, 0.5);
    expect[i] = sig / adapt_curve_stimulus(&hops[i], p.threshold);
  }
  double mean = (expect[0] + expect[1] + expect[2]) / 3, ss = 0;
  for (int i = 0; i < 3; i++) ss += (expect[i] - mean) * (expect[i] - mean);
  double sd = sqrt(ss / 2);
  AdaptPrescription rx;
  double reps[3];
  HlError err = {0};
  assert_int_equal(adapt_prescribe(&p, hops, 3, &rx, reps, &err), ADAPT_OK);
  for (int i = 0; i < 3; i++) assert_true(REL(reps[i], expect[i]) < 1e-5);
  assert_true(REL(rx.reps_mean, mean) < 1e-5);
  assert_true(REL(rx.reps_sd, sd) < 1e-4);
  assert_int_equal(rx.sets_per_session, (long)ceil(mean / 36));
  /* longer horizon: the same total spread over more sessions */
  p.weeks = 2;
  assert_int_equal(adapt_prescribe(&p, hops, 3, &rx, NULL, &err), ADAPT_OK);
  assert_int_equal(rx.sessions, 6);
  assert_int_equal(rx.sets_per_session, (long)ceil(mean / 72));
}

/* Paper-shaped hops (contact time and hop frequency of Cowburn 2024 per gravity level, peak
 * normalised quadriceps force rising with gravity): repetitions fall as gravity rises. */
static void test_adapt_repetitions_decrease_with_gravity(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  const double g[5] = {0.17, 0.25, 0.37, 0.50, 1.00};
  const double contact[5] = {0.29, 0.27, 0.28, 0.32, 0.34};
  const double freq[5] = {1.88, 2.33, 2.03, 2.16, 1.85};
  double prev = INFINITY;
  long prev_sets = 1L << 30;
  HlError err = {0};
  for (int i = 0; i < 5; i++) {
    AdaptCurve h = adapt_synthetic_hop(ct, cf, 201, 0.30 + 0.40 * g[i], contact[i], 1 / freq[i]);
    AdaptPrescription rx;
    assert_int_equal(adapt_prescribe(&p, &h, 1, &rx, NULL, &err), ADAPT_OK);
    assert_true(rx.reps_mean < prev);
    assert_true(rx.sets_per_session <= prev_sets);
    prev = rx.reps_mean;
    prev_sets = rx.sets_per_session;
  }
}

/* The disuse law with rate 0 is Eq. 5 exactly; with a rate, c relaxes towards the floor
 * between sessions by exp(-k dt), and the prescription grows to compensate. */
static void test_adapt_disuse_law(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  HlError err = {0};
  static double ht[201], hf[201]; /* not ct/cf: constant_curve below reuses those */
  AdaptCurve h = adapt_synthetic_hop(ht, hf, 201, 0.5, 0.3, 0.5);
  AdaptPrescription a, b;
  assert_int_equal(adapt_prescribe(&p, &h, 1, &a, NULL, &err), ADAPT_OK);
  p.law = "wisdom2015_disuse";
  assert_int_equal(adapt_prescribe(&p, &h, 1, &b, NULL, &err), ADAPT_OK);
  assert_true(a.reps_mean == b.reps_mean);
  assert_int_equal(a.sets_per_session, b.sets_per_session);
  assert_true(a.c_end == b.c_end);

  /* analytic: delta = 0, constant force: +a per session, decay by exp(-k dt) in between */
  p.delta = 0;
  p.tau = 100;
  p.disuse_rate = 0.1; /* per day */
  p.disuse_floor = 0.98;
  AdaptCurve c = constant_curve(0.7, 1.0);
  double cs[3], day = 86400;
  AdaptSchedule s = {.reps_per_session = 2, .max_sessions = 3, .session_interval = 2 * day, .c_session = cs};
  AdaptRun run;
  int st = adapt_simulate(&p, &c, &s, &run, &err);
  if (st != ADAPT_OK) print_message("%s\n", err.msg);
  assert_int_equal(st, ADAPT_OK);
  double e = exp(-0.1 * (2 * day - 2) / day), x = 1;
  for (int k = 0; k < 3; k++) {
    if (k > 0) x = 0.98 + (x - 0.98) * e;
    x += 0.01;
    assert_true(fabs(cs[k] - x) < 1e-8);
  }
  /* with disuse the paper's rule falls short and sets are added */
  p = (AdaptParams){0};
  adapt_params_default(&p);
  p.law = "wisdom2015_disuse";
  p.disuse_rate = 0.2;
  p.weeks = 2;
  AdaptPrescription d;
  assert_int_equal(adapt_prescribe(&p, &h, 1, &d, NULL, &err), ADAPT_OK);
  p.disuse_rate = 0;
  AdaptPrescription n;
  assert_int_equal(adapt_prescribe(&p, &h, 1, &n, NULL, &err), ADAPT_OK);
  assert_true(d.sets_per_session > n.sets_per_session);
  assert_true(d.c_end >= 1.0337);
  /* and it is the least such number: one set fewer falls short */
  p.disuse_rate = 0.2;
  static double c2[6];
  AdaptSchedule fewer = {.reps_per_session = (d.sets_per_session - 1) * 12, .reps_per_set = 12, .set_rest = 60,
                         .max_sessions = 6, .session_interval = 7 * 86400.0 / 3, .c_session = c2};
  assert_int_equal(adapt_simulate(&p, &h, &fewer, &run, &err), ADAPT_OK);
  assert_true(run.c_final < 1.0337);
}

static void test_adapt_prescription_table(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  static double t[2][1001], f[2][1001];
  AdaptCurve a = adapt_synthetic_hop(t[0], f[0], 1001, 0.45, 0.3, 0.5);
  AdaptCurve b = adapt_synthetic_hop(t[1], f[1], 1001, 0.19, 0.3, 0.5);
  AdaptPrescription rx[2];
  HlError err = {0};
  assert_int_equal(adapt_prescribe(&p, &a, 1, &rx[0], NULL, &err), ADAPT_OK);
  assert_int_equal(adapt_prescribe(&p, &b, 1, &rx[1], NULL, &err), ADAPT_NO_STIMULUS);
  FILE *fp = tmpfile();
  assert_non_null(fp);
  const char *names[2] = {"0.50 g", "0.17 g"};
  report_prescription_list(fp, &p, names, rx, 2);
  rewind(fp);
  char buf[2000];
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  buf[n] = '\0';
  fclose(fp);
  assert_non_null(strstr(buf, "| 0.50 g | 577 +- 0 | 17 | 51 sets = 612 reps | Feasible"));
  assert_non_null(strstr(buf, "| 0.17 g | none | - | - | Not feasible"));
}

static void test_adapt_law_registry(void **state) {
  (void)state;
  assert_true(adapt_law_count() >= 2);
  assert_string_equal(adapt_law_find(NULL)->name, "wisdom2015");
  assert_string_equal(adapt_law_find("wisdom2015_disuse")->name, "wisdom2015_disuse");
  assert_null(adapt_law_find("hill1938"));
  for (size_t i = 0; i < adapt_law_count(); i++) {
    const AdaptLaw *l = adapt_law_at(i);
    assert_non_null(l->rate);
    assert_ptr_equal(adapt_law_find(l->name), l);
  }
  assert_null(adapt_law_at(adapt_law_count()));
  assert_string_equal(adapt_status_name(ADAPT_NO_STIMULUS), "ADAPT_NO_STIMULUS");
}

static void test_adapt_rejects_bad_input(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  HlError err = {0};
  p.tau = -1;
  assert_int_equal(adapt_params_check(&p, &err), ADAPT_BAD_INPUT);
  assert_non_null(strstr(err.msg, "tau"));
  adapt_params_default(&p);
  p.c_max = 1;
  assert_int_equal(adapt_params_check(&p, &err), ADAPT_BAD_INPUT);
  assert_non_null(strstr(err.msg, "c_max"));
  adapt_params_default(&p);
  p.law = "nope";
  assert_int_equal(adapt_params_check(&p, &err), ADAPT_UNKNOWN_LAW);
  assert_non_null(strstr(err.msg, "'nope'"));
  adapt_params_default(&p);
  p.delta = NAN;
  assert_int_equal(adapt_params_check(&p, &err), ADAPT_BAD_INPUT);
  adapt_params_default(&p);
  double t[3] = {0, 0.2, 0.1}, f[3] = {0.5, 0.6, 0.5};
  AdaptCurve c = {t, f, 3};
  double reps;
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_BAD_INPUT);
  assert_non_null(strstr(err.msg, "sample 3"));
  t[2] = 0.3;
  f[1] = INFINITY;
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_BAD_INPUT);
  assert_non_null(strstr(err.msg, "not a finite number"));
  c.n = 1;
  assert_int_equal(adapt_curve_check(&c, &err), ADAPT_BAD_INPUT);
  /* a session longer than the interval between sessions */
  f[1] = 0.6;
  c.n = 3;
  AdaptSchedule s = {.reps_per_session = 100, .max_sessions = 2, .session_interval = 10};
  AdaptRun run;
  assert_int_equal(adapt_simulate(&p, &c, &s, &run, &err), ADAPT_BAD_INPUT);
  assert_non_null(strstr(err.msg, "longer than"));
  /* too few repetitions allowed */
  p.max_reps = 10;
  assert_int_equal(adapt_reps_to_target(&p, &c, &reps, &err), ADAPT_NOT_REACHED);
  assert_true(isinf(reps));
}

/* For k = 1, 2, ...: the k-th allocation fails; a clean error and no leak (ASan) each time. */
static void test_adapt_allocation_failures_are_clean(void **state) {
  (void)state;
  AdaptParams p;
  adapt_params_default(&p);
  static double t[2][101], f[2][101];
  AdaptCurve hops[2] = {adapt_synthetic_hop(t[0], f[0], 101, 0.7, 0.3, 0.5),
                        adapt_synthetic_hop(t[1], f[1], 101, 0.65, 0.3, 0.5)};
  HlError err = {0};
  int failures = 0;
  for (long k = 1; k < 50; k++) {
    AdaptPrescription rx;
    hl_alloc_fail_at(k);
    int st = adapt_prescribe(&p, hops, 2, &rx, NULL, &err);
    hl_alloc_fail_at(0);
    if (st == ADAPT_OK) break;
    assert_int_equal(st, ADAPT_NO_MEMORY);
    failures++;
  }
  assert_true(failures >= 2);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_adapt_linear_growth_with_delta_zero),
      cmocka_unit_test(test_adapt_below_threshold_gives_no_growth),
      cmocka_unit_test(test_adapt_saturation_stops_growth_at_cmax),
      cmocka_unit_test(test_adapt_integration_matches_closed_form),
      cmocka_unit_test(test_adapt_stimulus_is_exact_for_piecewise_linear),
      cmocka_unit_test(test_adapt_worked_example),
      cmocka_unit_test(test_adapt_condition_mean_and_sd),
      cmocka_unit_test(test_adapt_repetitions_decrease_with_gravity),
      cmocka_unit_test(test_adapt_disuse_law),
      cmocka_unit_test(test_adapt_prescription_table),
      cmocka_unit_test(test_adapt_law_registry),
      cmocka_unit_test(test_adapt_rejects_bad_input),
      cmocka_unit_test(test_adapt_allocation_failures_are_clean),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
