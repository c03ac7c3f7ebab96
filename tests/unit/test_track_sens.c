/* test_track_sens.c: the sensitivity re-solves (track_sens.c) on oracle case 01 (gait10dof18musc
 * walking, a short muscle-driven window): a zero change returns the kept solution, a stronger
 * muscle set needs less activation for the same motion, and the refusals. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/track.h"

#define CASE "01_gait10dof18musc_walk/"

typedef struct {
  OsimModel *m;
  DataTrial *tr;
  TrackSpec s;
  TrackResult r; /* the kept solution the re-solves start from */
} Fix;

static int setup(void **state) {
  static Fix f;
  memset(&f, 0, sizeof f);
  HlError e;
  if (osim_read_file(oracle_file(CASE "model/subject01.osim"), &f.m, &e)) return -1;
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.kinematics = oracle_file(CASE "reference/IK/subject01_walk_IK.mot");
  ds.grf = oracle_file(CASE "input/subject01_walk_grf.mot");
  ds.body_mass = osim_total_mass(f.m);
  if (data_trial_load(&ds, &f.tr, &e)) return -1;
  if (track_spec_defaults(&f.s, f.m, f.tr, &e)) return -1;
  f.s.t0 = 0.60, f.s.t1 = 0.80, f.s.solver.N = 5, f.s.solver.guesses = TRACK_GUESS_DATA;
  if (track_spec_add_muscles(&f.s, 400, &e)) return -1;
  if (track_solve(&f.s, &f.r, &e) != 0) {
    print_message("kept solve: %s %s\n", e.msg, f.r.message);
    return -1;
  }
  *state = &f;
  return 0;
}

static int teardown(void **state) {
  Fix *f = *state;
  track_result_free(&f->r);
  track_spec_free(&f->s);
  data_trial_free(f->tr);
  osim_free(f->m);
  return 0;
}

static double mean_activation(const TrackResult *r) {
  double s = 0;
  for (int k = 0; k < r->nt * r->nmuscles; k++) s += r->a[k];
  return s / (r->nt * r->nmuscles);
}

static void resolve(Fix *f, TrackSensParam p, double change, TrackResult *out) {
  TrackSens ts;
  HlError e = {0};
  double fm = f->s.muscles.mp[0].f_max, kt = f->s.muscles.mp[0].k_tendon;
  assert_int_equal(track_sens_spec(&f->s, &f->r, p, change, &ts, &e), 0);
  assert_ptr_equal(ts.spec.solver.warm, &ts.warm);
  assert_true(ts.spec.muscles.mp[0].f_max == (p == TRACK_SENS_F_MAX ? fm * (1 + change) : fm));
  assert_true(ts.spec.muscles.mp[0].k_tendon == (p == TRACK_SENS_K_TENDON ? kt * (1 + change) : kt));
  int rc = track_solve(&ts.spec, out, &e);
  if (rc) print_message("re-solve: %s %s\n", e.msg, out->message);
  assert_int_equal(rc, 0);
  assert_int_equal(out->nt, f->r.nt);
  track_sens_free(&ts);
  /* the kept spec is untouched (the copy has its own muscle parameters) */
  assert_true(f->s.muscles.mp[0].f_max == fm && f->s.muscles.mp[0].k_tendon == kt);
}

/* A change of 0 is the kept problem again: started at its optimum, IPOPT returns it. */
static void test_zero_change(void **state) {
  Fix *f = *state;
  for (int p = TRACK_SENS_F_MAX; p <= TRACK_SENS_K_TENDON; p++) {
    TrackResult r0;
    resolve(f, (TrackSensParam)p, 0, &r0);
    double dq = 0, da = 0;
    for (int k = 0; k < r0.nt * r0.ncoords; k++) dq = fmax(dq, fabs(r0.q[k] - f->r.q[k]));
    for (int k = 0; k < r0.nt * r0.nmuscles; k++) da = fmax(da, fabs(r0.a[k] - f->r.a[k]));
    double dobj = fabs(r0.obj[r0.guess] - f->r.obj[f->r.guess]) / fabs(f->r.obj[f->r.guess]);
    print_message("zero change (%d): %d iterations, |dq| %.2e rad, |da| %.2e, cost %.2e relative\n", p,
                  r0.iters[r0.guess], dq, da, dobj);
    /* the solver's tolerance is 1e-4 (scaled): the same optimum to well within it */
    if (!(dq < 1e-3 && da < 1e-2 && dobj < 1e-3)) fail_msg("zero change moved the solution: %g rad, %g, %g", dq, da, dobj);
    track_result_free(&r0);
  }
}

/* Stronger muscles (F_M0 x 1.2) carry the same moments at lower activation; weaker (x 0.8) at
 * higher: the sign of the change the re-solve must show. */
static void test_strength_monotone(void **state) {
  Fix *f = *state;
  double a0 = mean_activation(&f->r);
  TrackResult up, down;
  resolve(f, TRACK_SENS_F_MAX, 0.2, &up);
  resolve(f, TRACK_SENS_F_MAX, -0.2, &down);
  double au = mean_activation(&up), ad = mean_activation(&down);
  print_message("mean activation: %.4f nominal, %.4f at +20 %% F_M0, %.4f at -20 %%\n", a0, au, ad);
  assert_true(au < a0 && a0 < ad);
  track_result_free(&up);
  track_result_free(&down);
}

static void test_refusals(void **state) {
  Fix *f = *state;
  TrackSens ts;
  HlError e = {0};
  assert_true(track_sens_spec(&f->s, &f->r, TRACK_SENS_F_MAX, -1, &ts, &e) < 0);
  assert_non_null(strstr(e.msg, "-100"));
  assert_true(track_sens_spec(&f->s, &f->r, TRACK_SENS_F_MAX, NAN, &ts, &e) < 0);
  /* GRF as controls: no contact stiffness to change */
  assert_int_equal(track_sens_spec(&f->s, &f->r, TRACK_SENS_K_CONTACT, 0.5, &ts, &e), TRACK_SENS_NOT_APPLICABLE);
  track_sens_free(&ts);
  TrackSpec s0 = f->s;
  s0.muscles.n = 0; /* no muscles: no strength or tendon to change */
  assert_int_equal(track_sens_spec(&s0, &f->r, TRACK_SENS_K_TENDON, 0.2, &ts, &e), TRACK_SENS_NOT_APPLICABLE);
  track_sens_free(&ts);
  TrackResult none = f->r;
  none.sol_x = NULL;
  assert_true(track_sens_spec(&f->s, &none, TRACK_SENS_F_MAX, 0.1, &ts, &e) < 0);
  track_sens_free(&ts);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_refusals),
      cmocka_unit_test(test_zero_change),
      cmocka_unit_test(test_strength_monotone),
  };
  return oracle_run_group_tests(tests, setup, teardown);
}
