/* test_muscle.c: De Groote muscle model against the worked example of FORMULATION.md 1.9,
 * curve checks, derivatives against finite differences, activation dynamics, strength scaling. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/arena.h"
#include "hypoload/muscle.h"

#define DEG (M_PI / 180.0)

/* Compiles the outputs of muscle_hill for params p over inputs (a, ft, dft, lmt, vmt). */
enum { N_MOUT = 16 };
static SxFunc *muscle_func(const MuscleParams *p) {
  SxGraph *g = sx_graph_new();
  assert_non_null(g);
  Sx x[5];
  sx_sym_vec(g, "x", 5, x);
  MuscleIn in = {x[0], x[1], x[2], x[3], x[4]};
  MuscleOut o;
  muscle_hill(p, &in, &o);
  Sx y[N_MOUT] = {o.lt_norm, o.l_tendon, o.l_fibre, o.lm_norm, o.cos_alpha, o.v_tendon,
                  o.v_fibre, o.vm_norm, o.f_act_len, o.f_vel, o.fce_norm, o.fpe_norm, o.hill,
                  o.force_tendon, o.force_ce, o.force_pass};
  SxVec vin = {"x", 5, x}, vout = {"y", N_MOUT, y};
  HlError err = {0};
  SxFunc *f = sx_func_new("muscle", 1, &vin, 1, &vout, &err);
  if (!f) fail_msg("sx_func_new: %s", err.msg);
  sx_graph_free(g);
  return f;
}

static void eval(const SxFunc *f, const double *x, double *y) {
  double w[4096];
  assert_true(sx_func_work(f) <= 4096);
  const double *in[1] = {x};
  double *out[1] = {y};
  sx_func_eval(f, in, out, w);
}

static MuscleParams rf_params(double kt) {
  MuscleParams p;
  HlError he = {0};
  assert_int_equal(muscle_params_make("rf", 1169, 0.1142, 0.3104, 0.08726646259971647, 10, kt,
                                      &p, &he), 0);
  return p;
}

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

static void test_muscle_worked_example_kt35(void **state) {
  (void)state;
  MuscleParams p = rf_params(35);
  NEAR(p.v_max, 1.142, 1e-15);
  SxFunc *f = muscle_func(&p);
  double x[5] = {0.6, 0.5, 2.0, 0.43, -0.2}, y[N_MOUT];
  eval(f, x, y);
  const double tol = 1e-10;
  NEAR(y[0], 1.0327644526, tol);
  NEAR(y[1], 0.3205700861, tol);
  NEAR(y[2], 0.1098816271, tol);
  NEAR(y[3], 0.9621858763, tol);
  NEAR(y[4], 0.9958890930, tol);
  NEAR(acos(y[4]) / DEG, 5.1970315025, 1e-9);
  NEAR(y[5], 0.0236495238, tol);
  NEAR(y[6], -0.2227301214, tol);
  NEAR(y[7], -0.1950351326, tol);
  NEAR(y[8], 0.9855381334, tol);
  NEAR(y[9], 0.5591398394, tol);
  NEAR(y[10], 0.3286818289, tol);
  NEAR(y[11], 0.0144098930, tol);
  NEAR(y[12], -0.1583186963, tol);
  NEAR(y[13], 584.5, 1e-10);
  NEAR(y[14], 384.2290579736, 1e-9);
  NEAR(y[15], 16.8451649360, 1e-9);
  NEAR(0.1142 * sin(p.alpha_opt), 0.0099531858, tol);
  sx_func_free(f);
}

static void test_muscle_worked_example_kt20(void **state) {
  (void)state;
  MuscleParams p = rf_params(20);
  NEAR(muscle_tendon_shift(20), 0.017215059707, 1e-12);
  NEAR(muscle_tendon_shift(50), -0.018555840015, 1e-12);
  NEAR(muscle_tendon_shift(35), 0.0, 0.0);
  SxFunc *f = muscle_func(&p);
  double x[5] = {0.6, 0.5, 2.0, 0.43, -0.2}, y[N_MOUT];
  eval(f, x, y);
  NEAR(y[0], 1.0599267448, 1e-10);
  NEAR(y[3], 0.8886863823, 1e-10);
  NEAR(y[7], -0.2112001764, 1e-10);
  NEAR(y[12], -0.1985457834, 1e-10);
  sx_func_free(f);
}

/* One-input curve functions evaluated at a list of points. */
typedef Sx (*Curve1)(Sx);
static Sx tendon35(Sx x) { return muscle_curve_tendon(x, 35); }
static Sx tendon20(Sx x) { return muscle_curve_tendon(x, 20); }
static Sx tendon50(Sx x) { return muscle_curve_tendon(x, 50); }
static void check_curve(Curve1 c, int n, const double *x, const double *ref, double tol) {
  SxGraph *g = sx_graph_new();
  Sx s = sx_sym(g, "x");
  Sx y = c(s);
  SxVec vin = {"x", 1, &s}, vout = {"y", 1, &y};
  SxFunc *f = sx_func_new("curve", 1, &vin, 1, &vout, NULL);
  assert_non_null(f);
  for (int i = 0; i < n; i++) {
    double v;
    eval(f, &x[i], &v);
    if (fabs(v - ref[i]) > tol) fail_msg("curve at %g = %.12g, expected %.12g", x[i], v, ref[i]);
  }
  sx_func_free(f);
  sx_graph_free(g);
}

static void test_muscle_curves_match_spec(void **state) {
  (void)state;
  check_curve(muscle_curve_active_length, 5, (double[]){0.5, 0.8, 1.2, 1.5, 1.0},
              (double[]){0.0541023944, 0.8361545208, 0.7932046375, 0.2260177350, 0.9994334614}, 1e-10);
  check_curve(muscle_curve_velocity, 5, (double[]){-1, -0.5, 0.5, 1, 0},
              (double[]){0.0108354758, 0.2428281550, 1.5853693315, 1.7894826628, 1.0021192193}, 1e-10);
  check_curve(muscle_curve_passive_length, 5, (double[]){0.8, 1.0, 1.2, 1.5, 0.2},
              (double[]){0.0048279500, 0.0185672836, 0.0706897522, 0.5229060504, 0.0}, 1e-10);
  check_curve(tendon35, 4, (double[]){1.02, 1.04, 0.995, 1.0013755300},
              (double[]){0.2297750588, 0.7161483236, -0.05, 0.0}, 1e-9);
  /* the shift makes f_T(1) the same for every k_T (not zero) */
  check_curve(tendon20, 1, (double[]){1.0}, (double[]){-0.0117507567}, 1e-10);
  check_curve(tendon50, 1, (double[]){1.0}, (double[]){-0.0117507567}, 1e-10);
  check_curve(tendon35, 1, (double[]){1.0}, (double[]){-0.0117507567}, 1e-10);
}

/* The inverse tendon curve really inverts f_T, for several stiffnesses. */
static void test_muscle_tendon_inverse_roundtrip(void **state) {
  (void)state;
  double kts[3] = {20, 35, 50};
  for (int k = 0; k < 3; k++) {
    SxGraph *g = sx_graph_new();
    Sx s = sx_sym(g, "ft");
    Sx y = muscle_curve_tendon(muscle_curve_tendon_inv(s, kts[k]), kts[k]);
    SxVec vin = {"ft", 1, &s}, vout = {"y", 1, &y};
    SxFunc *f = sx_func_new("rt", 1, &vin, 1, &vout, NULL);
    for (double ft = 0; ft <= 5; ft += 0.25) {
      double v;
      eval(f, &ft, &v);
      NEAR(v, ft, 1e-12);
    }
    sx_func_free(f);
    sx_graph_free(g);
  }
}

/* Exact Jacobian through the numeric core against central differences, at several states. */
static void test_muscle_jacobian_matches_finite_differences(void **state) {
  (void)state;
  MuscleParams p = rf_params(35);
  SxFunc *f = muscle_func(&p);
  HlError err = {0};
  SxFunc *jf = sx_func_jacobian(f, 0, 0, &err);
  if (!jf) fail_msg("jacobian: %s", err.msg);
  const SxCsc *sp = sx_func_out_sparsity(jf, 0);
  assert_non_null(sp);
  assert_int_equal(sp->nrow, N_MOUT);
  assert_int_equal(sp->ncol, 5);
  double states[4][5] = {{0.6, 0.5, 2.0, 0.43, -0.2},
                         {0.05, 0.1, -3.0, 0.40, 0.5},
                         {1.0, 1.2, 10.0, 0.46, -1.0},
                         {0.3, 0.0, 0.0, 0.42, 0.0}};
  double jac[5 * N_MOUT];
  for (int s = 0; s < 4; s++) {
    double w[8192];
    assert_true(sx_func_work(jf) <= 8192);
    const double *in[1] = {states[s]};
    double *out[1] = {jac};
    sx_func_eval(jf, in, out, w);
    for (int j = 0; j < 5; j++) {
      double xp[5], xm[5], yp[N_MOUT], ym[N_MOUT];
      double h = 1e-6 * fmax(1.0, fabs(states[s][j]));
      memcpy(xp, states[s], sizeof xp);
      memcpy(xm, states[s], sizeof xm);
      xp[j] += h;
      xm[j] -= h;
      eval(f, xp, yp);
      eval(f, xm, ym);
      for (uint32_t i = 0; i < N_MOUT; i++) {
        double fd = (yp[i] - ym[i]) / (2 * h);
        long pos = sx_csc_find(sp, i, (uint32_t)j);
        double ad = pos >= 0 ? jac[pos] : 0.0;
        double tol = 1e-6 * fmax(1.0, fabs(fd));
        if (fabs(ad - fd) > tol)
          fail_msg("state %d: d y%u / d x%d = %.10g (AD) vs %.10g (FD)", s, i, j, ad, fd);
      }
    }
  }
  /* structure: the Hill residual depends on every input; the tendon length only on F~_T */
  for (int j = 0; j < 5; j++) assert_true(sx_csc_find(sp, 12, (uint32_t)j) >= 0);
  assert_true(sx_csc_find(sp, 0, 1) >= 0);
  for (int j = 0; j < 5; j++)
    if (j != 1) assert_true(sx_csc_find(sp, 0, (uint32_t)j) < 0);
  sx_func_free(jf);
  sx_func_free(f);
}

static void test_muscle_params_reject_bad_values(void **state) {
  (void)state;
  MuscleParams p;
  HlError he = {0};
  assert_int_equal(muscle_params_make("soleus_r", 3000, -0.05, 0.2, 0.3, 10, 35, &p, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "soleus_r"));
  assert_non_null(strstr(he.msg, "optimal_fiber_length"));
  assert_int_equal(muscle_params_make("x", 0, 0.05, 0.2, 0.3, 10, 35, &p, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "max_isometric_force"));
  assert_int_equal(muscle_params_make("x", 100, 0.05, 0.0, 0.3, 10, 35, &p, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "tendon_slack_length"));
  assert_int_equal(muscle_params_make("x", 100, 0.05, 0.2, 2.0, 10, 35, &p, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "pennation_angle_at_optimal"));
  assert_int_equal(muscle_params_make("x", 100, 0.05, 0.2, NAN, 10, 35, &p, &he), HL_ERR_INPUT);
  /* defaults: v_max = 10 l_opt, k_T = 35 */
  assert_int_equal(muscle_params_make("x", 100, 0.05, 0.2, 0.1, 0, 0, &p, &he), 0);
  NEAR(p.v_max, 0.5, 1e-15);
  NEAR(p.k_tendon, 35, 0);
}

/* Raasch activation with De Groote's deactivation: the two constraints are active exactly at
 * excitation 0 and 1, and muscle_excitation inverts the dynamics. */
static double raasch_adot(double e, double a) {
  double c1 = 1 / MUSCLE_TAU_ACT - 1 / MUSCLE_TAU_DEACT, c2 = 1 / MUSCLE_TAU_DEACT;
  return e <= a ? (e - a) / MUSCLE_TAU_DEACT : (e - a) * (c1 * e + c2);
}

static void test_muscle_activation_constraints(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[2];
  sx_sym_vec(g, "x", 2, x);
  Sx y[2];
  muscle_activation_constraints(x[0], x[1], &y[0], &y[1]);
  SxVec vin = {"x", 2, x}, vout = {"y", 2, y};
  SxFunc *f = sx_func_new("act", 1, &vin, 1, &vout, NULL);
  double lb[2], ub[2];
  muscle_activation_constraint_bounds(lb, ub);
  NEAR(ub[1], 66.66666666666667, 1e-12);
  double rl, ru;
  muscle_activation_rate_bounds(&rl, &ru);
  NEAR(rl, -16.666666666666668, 1e-12);
  NEAR(ru, 66.66666666666667, 1e-12);
  for (double a = 0; a <= 1.0001; a += 0.1) {
    double v[2], in[2];
    in[0] = a;
    in[1] = raasch_adot(0.0, a); /* e = 0: act1 = 0 */
    eval(f, in, v);
    NEAR(v[0], 0.0, 1e-12);
    in[1] = raasch_adot(1.0, a); /* e = 1: act2 = 1/tau_a */
    eval(f, in, v);
    NEAR(v[1], ub[1], 1e-10);
    for (double e = 0; e <= 1.0001; e += 0.125) {
      double ad = raasch_adot(e, a);
      NEAR(muscle_excitation(a, ad), e, 1e-12);
      in[1] = ad; /* every excitation in [0, 1] satisfies both constraints */
      eval(f, in, v);
      assert_true(v[0] >= lb[0] - 1e-12 && v[1] <= ub[1] + 1e-10);
    }
  }
  sx_func_free(f);
  sx_graph_free(g);
}

static void test_muscle_torque_actuator(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[2];
  sx_sym_vec(g, "x", 2, x);
  Sx y[2] = {muscle_torque_actuator_rate(x[0], x[1]),
             muscle_torque_actuator_torque(x[1], MUSCLE_TORQUE_MAX)};
  SxVec vin = {"x", 2, x}, vout = {"y", 2, y};
  SxFunc *f = sx_func_new("tau", 1, &vin, 1, &vout, NULL);
  double v[2];
  eval(f, (double[]){0.7, -0.35}, v);
  NEAR(v[0], 1.05 / 0.035, 1e-12);
  NEAR(v[1], -52.5, 1e-12);
  sx_func_free(f);
  sx_graph_free(g);
}

/* FORMULATION.md section 7: subject 1.82 m, 79.9 kg; the 80 Rajagopal MTUs. */
static const char *raj40[40] = {
    "addbrev", "addlong", "addmagDist", "addmagIsch", "addmagMid", "addmagProx", "bflh",
    "bfsh", "edl", "ehl", "fdl", "fhl", "gaslat", "gasmed", "glmax1", "glmax2", "glmax3",
    "glmed1", "glmed2", "glmed3", "glmin1", "glmin2", "glmin3", "grac", "iliacus", "perbrev",
    "perlong", "piri", "psoas", "recfem", "sart", "semimem", "semiten", "soleus", "tfl",
    "tibant", "tibpost", "vasint", "vaslat", "vasmed"};

static void test_muscle_strength_scaling_subject(void **state) {
  (void)state;
  NEAR(muscle_volume_total(1.82, 79.9), 8119.646, 1e-9);
  char names[80][24];
  const char *pn[80];
  double f0[80], lopt[80], vol[80], fmax[80], pv[80];
  for (int i = 0; i < 80; i++) {
    snprintf(names[i], sizeof names[i], "%s_%c", raj40[i % 40], i < 40 ? 'r' : 'l');
    pn[i] = names[i];
    f0[i] = 100.0 + 7.0 * (i % 40); /* generic forces only split groups */
    lopt[i] = strcmp(raj40[i % 40], "recfem") == 0 ? 0.0759 : 0.1;
  }
  HlError he = {0};
  assert_int_equal(muscle_strength_scale(80, pn, f0, lopt, 1.82, 79.9, MUSCLE_SPECIFIC_TENSION, vol, fmax, pv, &he), 0);
  int rf = 29, vl = 38;
  assert_string_equal(pn[rf], "recfem_r");
  NEAR(vol[rf], 307.7346, 1e-4);
  NEAR(vol[vl], 946.7507, 1e-4);
  NEAR(pv[rf], 1.9552, 1e-4);
  NEAR(pv[vl], 6.0153, 1e-4);
  NEAR(vol[rf] / 7.59, 40.545, 1e-3);
  NEAR(fmax[rf], 2432.7, 0.05);
  double sum_r = 0, sum_all = 0, glmax = 0;
  for (int i = 0; i < 80; i++) {
    sum_all += pv[i];
    if (i < 40) sum_r += pv[i];
    if (i >= 14 && i <= 16) glmax += vol[i];
  }
  NEAR(sum_all, 100.0, 1e-10);
  NEAR(sum_r, 50.0, 1e-10);
  NEAR(glmax, 0.1193 * 8119.646, 1e-9); /* group volume split, not duplicated */
  NEAR(vol[14] / vol[16], f0[14] / f0[16], 1e-12); /* in proportion to generic F_M0 */
  /* unknown muscle: error names it */
  pn[3] = "mystery_r";
  assert_int_equal(muscle_strength_scale(80, pn, f0, lopt, 1.82, 79.9, MUSCLE_SPECIFIC_TENSION, vol, fmax, pv, &he), HL_ERR_REF);
  assert_non_null(strstr(he.msg, "mystery_r"));
}

/* Parameters from the .osim reader for the Millard muscles of the Rajagopal model and the
 * Thelen muscles of arm26; a broken value names the file, line and muscle. */
static void test_muscle_params_from_osim(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file("04_rajagopal2015_run_muscle_geometry/model/subject01_RRA_Adjusted.osim"), &m, &oe) != 0)
    fail_msg("%s", oe.msg);
  int k = osim_find_muscle(m, "addlong_r");
  assert_true(k >= 0);
  MuscleParams p;
  HlError he = {0};
  assert_int_equal(muscle_params_from_osim(m, k, &p, &he), 0);
  NEAR(p.f_max, 916.79999999999995, 1e-9);
  NEAR(p.l_opt, 0.12010315809003697, 1e-15);
  NEAR(p.l_slack, 0.14629870398921968, 1e-15);
  NEAR(p.alpha_opt, 0.13777038999999999, 1e-15);
  NEAR(p.v_max, 10 * p.l_opt, 1e-15);
  NEAR(p.k_tendon, 35, 0);
  for (int i = 0; i < m->nmuscles; i++) assert_int_equal(muscle_params_from_osim(m, i, &p, &he), 0);
  m->muscles[k].optimal_fiber_length = -0.1;
  assert_int_equal(muscle_params_from_osim(m, k, &p, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "subject01_RRA_Adjusted.osim:"));
  assert_non_null(strstr(he.msg, "addlong_r"));
  assert_non_null(strstr(he.msg, "optimal_fiber_length"));
  assert_int_equal(muscle_params_from_osim(m, 999, &p, &he), HL_ERR_INPUT);
  osim_free(m);
  if (osim_read_file(oracle_file("05_arm26_elbow_flex/model/arm26.osim"), &m, &oe) != 0) fail_msg("%s", oe.msg);
  for (int i = 0; i < m->nmuscles; i++) assert_int_equal(muscle_params_from_osim(m, i, &p, &he), 0);
  osim_free(m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_muscle_worked_example_kt35),
      cmocka_unit_test(test_muscle_worked_example_kt20),
      cmocka_unit_test(test_muscle_curves_match_spec),
      cmocka_unit_test(test_muscle_tendon_inverse_roundtrip),
      cmocka_unit_test(test_muscle_jacobian_matches_finite_differences),
      cmocka_unit_test(test_muscle_params_reject_bad_values),
      cmocka_unit_test(test_muscle_activation_constraints),
      cmocka_unit_test(test_muscle_torque_actuator),
      cmocka_unit_test(test_muscle_strength_scaling_subject),
      cmocka_unit_test(test_muscle_params_from_osim),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
