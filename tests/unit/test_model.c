/* test_model.c: multibody kinematics, inverse dynamics and joint reactions on sx, against
 * closed forms, finite differences, energy balance and OpenSim's outputs (../shared/oracle). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>
#include "oracle_dir.h"
#include <libxml/parser.h>
#include <libxml/tree.h>

#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "oracle_table.h"

#define ORACLE ""

static OsimModel *load(const char *path) {
  OsimModel *m = NULL;
  HlError err;
  if (osim_read_file(path, &m, &err) != HL_OK) fail_msg("%s", err.msg);
  return m;
}

static OsimModel *load_mem(const char *xml) {
  OsimModel *m = NULL;
  HlError err;
  if (osim_read_memory(xml, strlen(xml), "mem.osim", &m, &err) != HL_OK) fail_msg("%s", err.msg);
  return m;
}

static ModelTree *tree(const OsimModel *m) {
  ModelTree *t = NULL;
  HlError err;
  if (model_tree_new(m, &t, &err)) fail_msg("%s", err.msg);
  return t;
}

/* Evaluate f with the given inputs into outputs (NULL entries skip). */
static void eval(const SxFunc *f, const double *const *in, double *const *out) {
  double *w = malloc(sx_func_work(f) * sizeof *w);
  sx_func_eval(f, in, out, w);
  free(w);
}

/* ---- functions on sx ------------------------------------------------------------------- */
static void test_fn_on_sx_matches_double(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01_v40000.osim"));
  OsimModel *r = load(oracle_file(ORACLE "models/RajagopalLaiUhlrich2023.osim"));
  const OsimFunction *fns[4] = {
    m->joints[osim_find_joint(m, "knee_r")].axes[3].fn, /* Multiplier(SimmSpline) */
    r->joints[osim_find_joint(r, "walker_knee_r")].axes[1].fn, /* PolynomialFunction */
    m->joints[osim_find_joint(m, "knee_r")].axes[0].fn, /* Linear */
    NULL};
  Arena a;
  arena_init(&a);
  double kx[4] = {-1, 0, 0.5, 2}, ky[4] = {1, 3, -2, 0};
  OsimFunction pl = {.kind = OSIM_FN_PIECEWISE_LINEAR, .n = 4, .x = kx, .y = ky};
  osim_function_fit(&pl, &a);
  fns[3] = &pl;
  for (int i = 0; i < 4; i++) {
    assert_non_null(fns[i]);
    SxGraph *g = sx_graph_new();
    Sx x = sx_sym(g, "x"), o[3];
    model_fn(fns[i], x, &o[0], &o[1], &o[2]);
    SxVec in = {"x", 1, &x}, out = {"f", 3, o};
    HlError se;
    SxFunc *f = sx_func_new("f", 1, &in, 1, &out, &se);
    if (!f) fail_msg("%s", se.msg);
    for (double t = -2.6; t < 2.6; t += 0.0173) {
      double v[3], d1, d2;
      const double *pin[1] = {&t};
      double *pout[1] = {v};
      eval(f, pin, pout);
      double ref = osim_function_eval(fns[i], t, &d1, &d2);
      assert_true(fabs(v[0] - ref) <= 1e-14 * (1 + fabs(ref)));
      assert_true(fabs(v[1] - d1) <= 1e-12 * (1 + fabs(d1)));
      assert_true(fabs(v[2] - d2) <= 1e-10 * (1 + fabs(d2)));
    }
    sx_func_free(f);
    sx_graph_free(g);
  }
  arena_free(&a);
  osim_free(m);
  osim_free(r);
}

/* ---- knot smoothing (model_fn_smooth; docs/TRACKING.md "Spline knots") -------------------- */
/* f, f', f'' of model_fn_smooth(eps) and f''' by automatic differentiation of f''. */
static SxFunc *fn_d3(const OsimFunction *f, double eps) {
  SxGraph *g = sx_graph_new();
  Sx x = sx_sym(g, "x"), o[4];
  model_fn_smooth(f, eps, x, &o[0], &o[1], &o[2]);
  assert_int_equal(sx_gradient(o[2], 1, &x, &o[3]), 0);
  SxVec in = {"x", 1, &x}, out = {"f", 4, o};
  HlError se;
  SxFunc *F = sx_func_new("f", 1, &in, 1, &out, &se);
  if (!F) fail_msg("%s", se.msg);
  sx_graph_free(g);
  return F;
}

static void fn_d3_eval(const SxFunc *F, double x, double o[4]) {
  const double *pin[1] = {&x};
  double *pout[1] = {o};
  eval(F, pin, pout);
}

/* Largest mismatch, relative to the derivative's size around the knot, between each AD
 * derivative (f', f'', f''') of the graph and the central difference of the one below it, at
 * the knot and at +- eps/4 .. 3 eps around it. */
static double knot_fd_mismatch(const SxFunc *F, double xk, double eps) {
  double worst = 0, big[3] = {0}, diff[3] = {0};
  for (int m = -12; m <= 12; m++) {
    double x = xk + m * eps / 4, h = 1e-3 * eps, o[4], p[4], q[4];
    fn_d3_eval(F, x, o);
    fn_d3_eval(F, x + h, p);
    fn_d3_eval(F, x - h, q);
    for (int r = 0; r < 3; r++) {
      big[r] = fmax(big[r], fabs(o[r + 1]));
      diff[r] = fmax(diff[r], fabs(o[r + 1] - (p[r] - q[r]) / (2 * h)));
    }
  }
  for (int r = 0; r < 3; r++) worst = fmax(worst, diff[r] / (big[r] + 1e-12));
  return worst;
}

/* The case 01 knee translations (SimmSpline: f''' jumps at every knot), a path spline with
 * three knots 0.17 mrad apart (the MovingPathPoint of rect_fem), a natural spline and a
 * piecewise-linear function, and a spline with a repeated knot. Exact: the graph's derivatives disagree with central differences
 * at the knots (a spline is C2 only, the f''' jump of the knee at -10 deg is 0.44 m/rad^3).
 * Smoothed: C-infinity (AD = central differences to 1e-5 everywhere around every knot), equal
 * to the exact function far from knots and within the documented bounds near them. */
static void test_fn_smooth_knots(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01.osim"));
  int jk = osim_find_joint(m, "knee_r");
  Arena a;
  arena_init(&a);
  double px[17] = {-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066,
                   -0.174533, 0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944};
  double py[17] = {0.0155805, 0.0179938, 0.0275081, 0.0296564, 0.0307615, 0.0365695, 0.0422074, 0.0450902, 0.048391,
                   0.0534299, 0.0617576, 0.0617669, 0.0617762, 0.0633083, 0.066994, 0.0733035, 0.0573481};
  OsimFunction path = {.kind = OSIM_FN_SIMM_SPLINE, .n = 17, .x = px, .y = py};
  OsimFunction nat = {.kind = OSIM_FN_NATURAL_SPLINE, .n = 17, .x = px, .y = py};
  double kx[4] = {-1, 0, 0.5, 2}, ky[4] = {1, 3, -2, 0};
  OsimFunction pl = {.kind = OSIM_FN_PIECEWISE_LINEAR, .n = 4, .x = kx, .y = ky};
  double rx[5] = {-1, 0, 0, 0.5, 2}, ry[5] = {1, 2, 2, 0, 1}; /* a repeated knot */
  OsimFunction rep = {.kind = OSIM_FN_SIMM_SPLINE, .n = 5, .x = rx, .y = ry};
  assert_int_equal(osim_function_fit(&rep, &a), 0);
  assert_int_equal(osim_function_fit(&path, &a), 0);
  assert_int_equal(osim_function_fit(&nat, &a), 0);
  assert_int_equal(osim_function_fit(&pl, &a), 0);
  const OsimFunction *fns[6] = {m->joints[jk].axes[3].fn, m->joints[jk].axes[4].fn, &path, &nat, &pl, &rep};
  const double eps = 0.005;
  for (int i = 0; i < 6; i++) {
    const OsimFunction *f = fns[i], *s = f->kind == OSIM_FN_MULTIPLIER ? f->inner : f;
    double sc = f->kind == OSIM_FN_MULTIPLIER ? fabs(f->scale) : 1;
    assert_true(s->n >= 4);
    SxFunc *E = fn_d3(f, 0), *S = fn_d3(f, eps);
    /* jumps: f''' at the interior knots, f'' at the end knots */
    double J = 0, K = 0;
    for (int k = 1; k < s->n - 1; k++) J = fmax(J, sc * 6 * fabs(s->d[k] - s->d[k - 1]));
    K = sc * fmax(2 * fabs(s->c[0]), fabs(2 * s->c[s->n - 2] + 6 * s->d[s->n - 2] * (s->x[s->n - 1] - s->x[s->n - 2])));
    double worst_exact = 0, worst_smooth = 0;
    for (int k = 0; k < s->n; k++) {
      worst_exact = fmax(worst_exact, knot_fd_mismatch(E, s->x[k], eps));
      worst_smooth = fmax(worst_smooth, knot_fd_mismatch(S, s->x[k], eps));
    }
    print_message("  function %d: %d knots, max f''' jump %.3g, end f'' jump %.3g; AD vs central differences "
                  "around the knots: exact %.2g, smoothed %.2g (relative)\n", i, s->n, J, K, worst_exact, worst_smooth);
    assert_true(worst_exact > 0.05); /* the exact function is not smooth at its knots */
    assert_true(worst_smooth < 1e-5);
    /* agreement with the exact function */
    double dv = 0, d1 = 0, d2 = 0;
    for (double x = s->x[0] - 0.3; x <= s->x[s->n - 1] + 0.3; x += 1.3e-4) {
      double oe[4], os[4], near = HUGE_VAL;
      fn_d3_eval(E, x, oe);
      fn_d3_eval(S, x, os);
      for (int k = 0; k < s->n; k++) near = fmin(near, fabs(x - s->x[k]));
      if (near > 40 * eps) {
        for (int r = 0; r < 3; r++) assert_true(fabs(oe[r] - os[r]) <= 1e-13 * (1 + fabs(oe[r])));
        continue;
      }
      dv = fmax(dv, fabs(oe[0] - os[0]));
      d1 = fmax(d1, fabs(oe[1] - os[1]));
      d2 = fmax(d2, fabs(oe[2] - os[2]));
    }
    print_message("    smoothed - exact near knots: f %.3g, f' %.3g, f'' %.3g\n", dv, d1, d2);
    if (s->kind != OSIM_FN_PIECEWISE_LINEAR) {
      /* knots closer than eps interact, so the bounds of model.h are for isolated knots: allow
       * the sum over a cluster (at most 3 here) */
      assert_true(dv <= 3 * (0.22 * J * eps * eps * eps + 0.25 * K * eps * eps) + 1e-15);
      assert_true(d1 <= 3 * (0.13 * J * eps * eps + 0.18 * K * eps) + 1e-13);
      assert_true(d2 <= 3 * (0.14 * J * eps + 0.5 * K) + 1e-12);
    }
    sx_func_free(E);
    sx_func_free(S);
  }
  arena_free(&a);
  osim_free(m);
}

/* The inverse dynamics' Jacobian with respect to knee_angle_r jumps across the -10 deg knot
 * with OpenSim's splines (the knee moves at -3.8 rad/s there in the walking trial; the f'' qd^2
 * of the knee translations has a kink) and is continuous with the smoothed ones. */
static void test_id_jacobian_across_knee_knot(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01.osim"));
  ModelTree *t = tree(m);
  int n = m->ncoords, ck = osim_find_coord(m, "knee_angle_r"), ch = osim_find_coord(m, "hip_flexion_r");
  double q[16] = {0}, qd[16] = {0}, qdd[16] = {0}, grav[3] = {0, -9.80665, 0}, knot = -0.174533;
  assert_true(n <= 16 && ck >= 0 && ch >= 0);
  q[ch] = 0.3, qd[ch] = 1.0, qd[ck] = -3.8, qdd[ck] = 6.0;
  for (int pass = 0; pass < 2; pass++) {
    t->fn_smooth = pass ? 0.005 : 0;
    HlError err;
    SxFunc *F = model_id_func_new(t, 0, NULL, &err);
    if (!F) fail_msg("%s", err.msg);
    HlError se;
    SxFunc *Jf = sx_func_jacobian(F, 0, 0, &se);
    if (!Jf) fail_msg("%s", se.msg);
    const SxCsc *sp = sx_func_out_sparsity(Jf, 0);
    double *jac = malloc((sp->nnz + 1) * sizeof *jac), side[2][2];
    for (int s = 0; s < 2; s++) {
      q[ck] = knot + (s ? 1e-7 : -1e-7);
      const double *pin[5] = {q, qd, qdd, grav, NULL};
      double *pout[1] = {jac};
      eval(Jf, pin, pout);
      side[s][0] = side[s][1] = 0;
      for (uint32_t p = sp->colptr[ck]; p < sp->colptr[ck + 1]; p++) {
        if ((int)sp->row[p] == ch) side[s][0] = jac[p];
        if ((int)sp->row[p] == ck) side[s][1] = jac[p];
      }
    }
    double jump = fmax(fabs(side[1][0] - side[0][0]), fabs(side[1][1] - side[0][1]));
    print_message("  %s: d tau_hip/d q_knee %.4f | %.4f, d tau_knee/d q_knee %.4f | %.4f N m/rad\n",
                  pass ? "smoothed" : "exact", side[0][0], side[1][0], side[0][1], side[1][1]);
    if (pass) assert_true(jump < 1e-3);
    else assert_true(jump > 1.0);
    free(jac);
    sx_func_free(Jf);
    sx_func_free(F);
  }
  model_tree_free(t);
  osim_free(m);
}

/* ---- case 07: point kinematics ----------------------------------------------------------- */
static void test_case07_point_kinematics(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "07_double_pendulum_point_kinematics/model/double_pendulum.osim"));
  ModelTree *t = tree(m);
  int body = osim_find_body(m, "rod2");
  double pt[3] = {0, 0, 0};
  HlError err;
  SxFunc *f = model_station_func_new(t, 1, &body, pt, &err);
  if (!f) fail_msg("%s", err.msg);
  Table in, ref;
  assert_int_equal(table_read(oracle_file(ORACLE "07_double_pendulum_point_kinematics/input/double_pendulum_run.sto"), &in), 0);
  assert_int_equal(table_read(oracle_file(ORACLE "07_double_pendulum_point_kinematics/reference/double_pendulum_PointKinematics_COM_pos.sto"), &ref), 0);
  assert_int_equal(in.nrows, ref.nrows);
  double maxe = 0;
  double *w = malloc(sx_func_work(f) * sizeof *w);
  for (int r = 0; r < in.nrows; r++) {
    double q[2] = {table_at(&in, r, 1) * M_PI / 180, table_at(&in, r, 2) * M_PI / 180}, x[3];
    const double *pin[3] = {q, NULL, NULL};
    double *pout[3] = {x, NULL, NULL};
    sx_func_eval(f, pin, pout, w);
    for (int k = 0; k < 3; k++) maxe = fmax(maxe, fabs(x[k] - table_at(&ref, r, 1 + k)));
  }
  print_message("case 07: max |position error| %.2e m over %d frames\n", maxe, in.nrows);
  assert_true(maxe < 1e-7); /* MANIFEST tolerance; the reference prints 8 decimals */
  free(w);
  table_free(&in);
  table_free(&ref);
  sx_func_free(f);
  model_tree_free(t);
  osim_free(m);
}

/* ---- analytic checks ------------------------------------------------------------------- */
static void id_eval(const SxFunc *f, const double *q, const double *qd, const double *qdd, const double *g,
                    const double *loads, double *tau, double *react) {
  const double *pin[5] = {q, qd, qdd, g, loads};
  double *pout[2] = {tau, react};
  eval(f, pin, pout);
}

/* Double pendulum of point masses (rods of case 07: 1 kg at 0.5 m below each joint, no
 * inertia): tau = sum_b J_b^T m (a_b - g), with J and a written out by hand. */
static void test_double_pendulum_closed_form(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "07_double_pendulum_point_kinematics/model/double_pendulum.osim"));
  ModelTree *t = tree(m);
  HlError err;
  SxFunc *f = model_id_func_new(t, 0, NULL, &err);
  if (!f) fail_msg("%s", err.msg);
  srand(7);
  for (int trial = 0; trial < 50; trial++) {
    double q[2], qd[2], qdd[2], g[3] = {0, -9.80665 * (trial % 3) / 2.0, 0}, tau[2];
    for (int i = 0; i < 2; i++) {
      q[i] = 3.0 * rand() / RAND_MAX - 1.5;
      qd[i] = 4.0 * rand() / RAND_MAX - 2.0;
      qdd[i] = 10.0 * rand() / RAND_MAX - 5.0;
    }
    id_eval(f, q, qd, qdd, g, NULL, tau, NULL);
    double l = 0.5, s = q[0] + q[1], sd = qd[0] + qd[1], sdd = qdd[0] + qdd[1];
    double a1[2] = {l * (cos(q[0]) * qdd[0] - sin(q[0]) * qd[0] * qd[0]), l * (sin(q[0]) * qdd[0] + cos(q[0]) * qd[0] * qd[0])};
    double a2[2] = {a1[0] + l * (cos(s) * sdd - sin(s) * sd * sd), a1[1] + l * (sin(s) * sdd + cos(s) * sd * sd)};
    double F1[2] = {a1[0] - g[0], a1[1] - g[1]}, F2[2] = {a2[0] - g[0], a2[1] - g[1]};
    double J1[2] = {l * cos(q[0]), l * sin(q[0])}, J2s[2] = {l * cos(s), l * sin(s)};
    double t1 = J1[0] * F1[0] + J1[1] * F1[1] + (J1[0] + J2s[0]) * F2[0] + (J1[1] + J2s[1]) * F2[1];
    double t2 = J2s[0] * F2[0] + J2s[1] * F2[1];
    assert_true(fabs(tau[0] - t1) < 1e-12 && fabs(tau[1] - t2) < 1e-12);
  }
  sx_func_free(f);
  model_tree_free(t);
  osim_free(m);
}

static const char *free_body_xml =
    "<OpenSimDocument Version=\"40000\"><Model name=\"fb\"><gravity>0 -9.81 0</gravity><Ground name=\"ground\"/>"
    "<BodySet><objects><Body name=\"b\"><mass>2.5</mass><mass_center>0.1 -0.2 0.05</mass_center>"
    "<inertia>0.3 0.2 0.4 0.01 -0.02 0.03</inertia></Body></objects></BodySet>"
    "<JointSet><objects><FreeJoint name=\"free\"><socket_parent_frame>/ground</socket_parent_frame>"
    "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"rx\"/>"
    "<Coordinate name=\"ry\"/><Coordinate name=\"rz\"/><Coordinate name=\"tx\"/><Coordinate name=\"ty\"/>"
    "<Coordinate name=\"tz\"/></coordinates></FreeJoint></objects></JointSet></Model></OpenSimDocument>";

/* A free body: with no rotation rates, the translational generalized forces are m (a - g)
 * (a = the translation accelerations, here also of the mass centre) and the rotational ones
 * are zero when the body's mass centre is at the origin-free point of the load; with an
 * external force m (a_c - g) applied at the mass centre and the matching torque, tau = 0. */
static void test_free_body(void **state) {
  (void)state;
  OsimModel *m = load_mem(free_body_xml);
  ModelTree *t = tree(m);
  HlError err;
  int body = 1;
  ModelLoadSpec spec = {1, 0, 0};
  SxFunc *f = model_id_func_new(t, 1, &spec, &err);
  if (!f) fail_msg("%s", err.msg);
  double q[6] = {0.3, -0.4, 1.1, 0.2, 1.0, -0.5}, qd[6] = {0}, qdd[6] = {0, 0, 0, 1.5, -2.0, 0.7};
  double g[3] = {0, -9.81, 0}, loads[9] = {0}, tau[6];
  id_eval(f, q, qd, qdd, g, loads, tau, NULL);
  double mass = 2.5;
  for (int k = 0; k < 3; k++) assert_true(fabs(tau[3 + k] - mass * (qdd[3 + k] - g[k])) < 1e-12);
  /* applying exactly that force at the mass centre cancels everything */
  SxFunc *s = model_station_func_new(t, 1, &body, m->bodies[1].com, &err);
  double c[3];
  const double *pin[3] = {q, qd, qdd};
  double *pout[3] = {c, NULL, NULL};
  eval(s, pin, pout);
  for (int k = 0; k < 3; k++) loads[k] = c[k], loads[3 + k] = mass * (qdd[3 + k] - g[k]);
  id_eval(f, q, qd, qdd, g, loads, tau, NULL);
  for (int k = 0; k < 6; k++) assert_true(fabs(tau[k]) < 1e-12);
  sx_func_free(s);
  sx_func_free(f);
  model_tree_free(t);
  osim_free(m);
}

/* Built-in joint types equal their CustomJoint spelling: a Gimbal (X-Y-Z) and a Planar joint
 * against CustomJoints with the same axes, identity functions and offset frames. */
static const char *joint_pair_xml =
    "<OpenSimDocument Version=\"40000\"><Model name=\"jp\"><Ground name=\"ground\"/><BodySet><objects>"
    "<Body name=\"a\"><mass>2</mass><mass_center>0.1 -0.3 0.05</mass_center><inertia>0.2 0.1 0.3 0.01 0 -0.02</inertia></Body>"
    "<Body name=\"b\"><mass>1.5</mass><mass_center>0 -0.2 0.1</mass_center><inertia>0.1 0.2 0.1 0 0.01 0</inertia></Body>"
    "</objects></BodySet><JointSet><objects>%s</objects></JointSet></Model></OpenSimDocument>";
static const char *frames_a =
    "<socket_parent_frame>g_off</socket_parent_frame><socket_child_frame>a_off</socket_child_frame>"
    "<frames><PhysicalOffsetFrame name=\"g_off\"><socket_parent>/ground</socket_parent><translation>0 1 0</translation>"
    "<orientation>0.1 0.2 0.3</orientation></PhysicalOffsetFrame><PhysicalOffsetFrame name=\"a_off\"><socket_parent>/bodyset/a</socket_parent>"
    "<translation>0 0.2 0</translation><orientation>-0.2 0 0.4</orientation></PhysicalOffsetFrame></frames>";
static const char *frames_b =
    "<socket_parent_frame>/bodyset/a</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>";

static void test_builtin_joints_equal_custom(void **state) {
  (void)state;
  char j1[4096], j2[4096], x1[8192], x2[8192];
#define LIN "<LinearFunction><coefficients>1 0</coefficients></LinearFunction>"
#define AX(nm, c, a) "<TransformAxis name=\"" nm "\"><coordinates>" c "</coordinates><axis>" a "</axis>" LIN "</TransformAxis>"
  snprintf(j1, sizeof j1,
           "<GimbalJoint name=\"j1\">%s<coordinates><Coordinate name=\"r1\"/><Coordinate name=\"r2\"/><Coordinate name=\"r3\"/></coordinates></GimbalJoint>"
           "<PlanarJoint name=\"j2\">%s<coordinates><Coordinate name=\"rz\"/><Coordinate name=\"tx\"/><Coordinate name=\"ty\"/></coordinates></PlanarJoint>",
           frames_a, frames_b);
  snprintf(j2, sizeof j2,
           "<CustomJoint name=\"j1\">%s<coordinates><Coordinate name=\"r1\"/><Coordinate name=\"r2\"/><Coordinate name=\"r3\"/></coordinates>"
           "<SpatialTransform>" AX("rotation1", "r1", "1 0 0") AX("rotation2", "r2", "0 1 0") AX("rotation3", "r3", "0 0 1") "</SpatialTransform></CustomJoint>"
           "<CustomJoint name=\"j2\">%s<coordinates><Coordinate name=\"rz\"/><Coordinate name=\"tx\"/><Coordinate name=\"ty\"/></coordinates>"
           "<SpatialTransform>" AX("rotation1", "rz", "0 0 1") AX("translation1", "tx", "1 0 0") AX("translation2", "ty", "0 1 0") "</SpatialTransform></CustomJoint>",
           frames_a, frames_b);
  snprintf(x1, sizeof x1, joint_pair_xml, j1);
  snprintf(x2, sizeof x2, joint_pair_xml, j2);
  OsimModel *m1 = load_mem(x1), *m2 = load_mem(x2);
  ModelTree *t1 = tree(m1), *t2 = tree(m2);
  HlError err;
  SxFunc *f1 = model_id_func_new(t1, 0, NULL, &err), *f2 = model_id_func_new(t2, 0, NULL, &err);
  assert_non_null(f1);
  assert_non_null(f2);
  srand(5);
  for (int trial = 0; trial < 20; trial++) {
    double q[6], qd[6], qdd[6], g[3] = {0.3, -9.81, 0.1}, ta[6], tb[6];
    for (int i = 0; i < 6; i++) q[i] = 2.0 * rand() / RAND_MAX - 1, qd[i] = 2.0 * rand() / RAND_MAX - 1, qdd[i] = 2.0 * rand() / RAND_MAX - 1;
    id_eval(f1, q, qd, qdd, g, NULL, ta, NULL);
    id_eval(f2, q, qd, qdd, g, NULL, tb, NULL);
    for (int i = 0; i < 6; i++) assert_true(fabs(ta[i] - tb[i]) < 1e-12 * (1 + fabs(ta[i])));
  }
  sx_func_free(f1), sx_func_free(f2);
  model_tree_free(t1), model_tree_free(t2);
  osim_free(m1), osim_free(m2);
}

/* A load given in a body's frame (force, torque and point in body axes) equals the same load
 * converted to ground by hand, for a Gimbal body at arbitrary angles. */
static void test_loads_in_body_frames(void **state) {
  (void)state;
  const char *x =
      "<OpenSimDocument Version=\"40000\"><Model name=\"g\"><Ground name=\"ground\"/><BodySet><objects>"
      "<Body name=\"b\"><mass>2</mass><mass_center>0.1 0.2 0</mass_center><inertia>0.1 0.2 0.3 0 0 0</inertia></Body>"
      "</objects></BodySet><JointSet><objects><GimbalJoint name=\"j\">"
      "<socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>"
      "<coordinates><Coordinate name=\"a\"/><Coordinate name=\"b\"/><Coordinate name=\"c\"/></coordinates>"
      "</GimbalJoint></objects></JointSet></Model></OpenSimDocument>";
  OsimModel *m = load_mem(x);
  ModelTree *t = tree(m);
  HlError err;
  ModelLoadSpec sb = {1, 1, 1}, sg = {1, 0, 0};
  SxFunc *fb = model_id_func_new(t, 1, &sb, &err), *fg = model_id_func_new(t, 1, &sg, &err);
  assert_non_null(fb);
  assert_non_null(fg);
  double q[3] = {0.4, -0.7, 1.2}, qd[3] = {0.1, 0.2, -0.3}, qdd[3] = {1, -1, 0.5}, g[3] = {0, -9.81, 0};
  double c1 = cos(q[0]), s1 = sin(q[0]), c2 = cos(q[1]), s2 = sin(q[1]), c3 = cos(q[2]), s3 = sin(q[2]);
  double R[9] = {c2 * c3, -c2 * s3, s2, c1 * s3 + s1 * s2 * c3, c1 * c3 - s1 * s2 * s3, -s1 * c2,
                 s1 * s3 - c1 * s2 * c3, s1 * c3 + c1 * s2 * s3, c1 * c2};
  double lb[9] = {0.05, -0.1, 0.2, 3, -4, 5, 0.3, 0.2, -0.1}, lg[9], tb[3], tg[3];
  for (int part = 0; part < 3; part++)
    for (int i = 0; i < 3; i++)
      lg[3 * part + i] = R[3 * i] * lb[3 * part] + R[3 * i + 1] * lb[3 * part + 1] + R[3 * i + 2] * lb[3 * part + 2];
  id_eval(fb, q, qd, qdd, g, lb, tb, NULL);
  id_eval(fg, q, qd, qdd, g, lg, tg, NULL);
  for (int i = 0; i < 3; i++) assert_true(fabs(tb[i] - tg[i]) < 1e-12);
  sx_func_free(fb), sx_func_free(fg);
  model_tree_free(t);
  osim_free(m);
}

/* ID is linear in qdd with a symmetric positive-definite mass matrix, and for a passive chain
 * the power sum(tau qd) equals dE/dt (E = kinetic + potential energy, d/dt by central
 * differences along q(t) = q0 + qd0 t + qdd0 t^2 / 2). Gait model: splines, couplings. */
static void mass_matrix_and_energy_balance(const char *path) {
  OsimModel *m = load(path);
  ModelTree *t = tree(m);
  HlError err;
  int n = m->ncoords;
  SxFunc *f = model_id_func_new(t, 0, NULL, &err);
  if (!f) fail_msg("%s", err.msg);
  /* energy function built here from the kinematics */
  SxGraph *gr = sx_graph_new();
  Arena a;
  arena_init(&a);
  Sx *q = arena_alloc(&a, (size_t)n * sizeof(Sx)), *qd = arena_alloc(&a, (size_t)n * sizeof(Sx));
  sx_sym_vec(gr, "q", (uint32_t)n, q);
  sx_sym_vec(gr, "qd", (uint32_t)n, qd);
  ModelKin k;
  assert_int_equal(model_kin(t, gr, q, qd, NULL, &a, &k, &err), 0);
  Sx E = sx_num(gr, 0.0);
  for (int b = 1; b < m->nbodies; b++) {
    const OsimBody *ob = &m->bodies[b];
    SxV3 com = sx_v3_num(gr, ob->com[0], ob->com[1], ob->com[2]);
    SxV3 v = model_station_vel(&k, b, com), c = model_station_pos(&k, b, com);
    E = sx_add(E, sx_mulc(sx_v3_dot(v, v), 0.5 * ob->mass));
    E = sx_sub(E, sx_mulc(sx_add(sx_add(sx_mulc(c.x, m->gravity[0]), sx_mulc(c.y, m->gravity[1])), sx_mulc(c.z, m->gravity[2])), ob->mass));
    const double *I = ob->inertia;
    double Im[9] = {I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2]};
    SxV3 wb = sx_m33_tmulv(k.body[b].R, k.body[b].w);
    E = sx_add(E, sx_mulc(sx_v3_dot(wb, sx_m33_mulv(sx_m33_num(gr, Im), wb)), 0.5));
  }
  SxVec in[2] = {{"q", (uint32_t)n, q}, {"qd", (uint32_t)n, qd}}, out = {"E", 1, &E};
  HlError se;
  SxFunc *ef = sx_func_new("energy", 2, in, 1, &out, &se);
  if (!ef) fail_msg("%s", se.msg);
  static double M[64][64];
  double q0[64], v0[64], a0[64], zero[64] = {0}, tau[64], tau0[64];
  assert_true(n <= 64);
  srand(3);
  for (int i = 0; i < n; i++) {
    q0[i] = 0.8 * rand() / RAND_MAX - 0.6;
    v0[i] = 2.0 * rand() / RAND_MAX - 1.0;
    a0[i] = 4.0 * rand() / RAND_MAX - 2.0;
  }
  double g0[3] = {0, 0, 0};
  id_eval(f, q0, zero, zero, g0, NULL, tau0, NULL);
  for (int j = 0; j < n; j++) {
    double e[64] = {0};
    e[j] = 1;
    id_eval(f, q0, zero, e, g0, NULL, tau, NULL);
    for (int i = 0; i < n; i++) M[i][j] = tau[i] - tau0[i];
  }
  for (int i = 0; i < n; i++) {
    assert_true(M[i][i] > 0);
    for (int j = 0; j < n; j++) assert_true(fabs(M[i][j] - M[j][i]) < 1e-10 * (1 + fabs(M[i][j])));
  }
  double h = 1e-5, Ep, Em, qp[64], qm[64], vp[64], vm[64];
  for (int i = 0; i < n; i++) {
    qp[i] = q0[i] + v0[i] * h + 0.5 * a0[i] * h * h, vp[i] = v0[i] + a0[i] * h;
    qm[i] = q0[i] - v0[i] * h + 0.5 * a0[i] * h * h, vm[i] = v0[i] - a0[i] * h;
  }
  const double *pp[2] = {qp, vp}, *pm[2] = {qm, vm};
  double *op[1] = {&Ep}, *om[1] = {&Em};
  eval(ef, pp, op);
  eval(ef, pm, om);
  id_eval(f, q0, v0, a0, m->gravity, NULL, tau, NULL);
  double power = 0;
  for (int i = 0; i < n; i++) power += tau[i] * v0[i];
  double dE = (Ep - Em) / (2 * h);
  print_message("%s: energy balance: sum tau qd = %.9f W, dE/dt = %.9f W\n", strrchr(path, '/') + 1, power, dE);
  assert_true(fabs(power - dE) < 1e-5 * (1 + fabs(power)));
  sx_func_free(ef);
  sx_func_free(f);
  sx_graph_free(gr);
  arena_free(&a);
  model_tree_free(t);
  osim_free(m);
}

static void test_mass_matrix_and_energy_balance(void **state) {
  (void)state;
  mass_matrix_and_energy_balance(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01.osim"));
  mass_matrix_and_energy_balance(oracle_file(ORACLE "models/RajagopalLaiUhlrich2023.osim")); /* 3-D, polynomials */
}

/* Station Jacobian times qd equals the station velocity (Rajagopal: universal joints, splines). */
static void test_station_jacobian(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "models/Rajagopal2016.osim"));
  ModelTree *t = tree(m);
  HlError err;
  int n = m->ncoords, body = osim_find_body(m, "hand_r");
  SxGraph *gr = sx_graph_new();
  Arena a;
  arena_init(&a);
  Sx *q = arena_alloc(&a, (size_t)n * sizeof(Sx)), *qd = arena_alloc(&a, (size_t)n * sizeof(Sx));
  Sx *J = arena_alloc(&a, (size_t)(3 * n) * sizeof(Sx));
  sx_sym_vec(gr, "q", (uint32_t)n, q);
  sx_sym_vec(gr, "qd", (uint32_t)n, qd);
  ModelKin k;
  assert_int_equal(model_kin(t, gr, q, qd, NULL, &a, &k, &err), 0);
  SxV3 p = sx_v3_num(gr, 0.01, -0.08, 0.02);
  SxV3 v = model_station_vel(&k, body, p);
  model_station_jac(&k, body, p, J);
  Sx o[6] = {v.x, v.y, v.z, sx_dot(gr, (uint32_t)n, J, qd), sx_dot(gr, (uint32_t)n, J + n, qd),
             sx_dot(gr, (uint32_t)n, J + 2 * n, qd)};
  SxVec in[2] = {{"q", (uint32_t)n, q}, {"qd", (uint32_t)n, qd}}, out = {"o", 6, o};
  HlError se;
  SxFunc *f = sx_func_new("jac", 2, in, 1, &out, &se);
  if (!f) fail_msg("%s", se.msg);
  double qv[64], vv[64], r[6];
  srand(11);
  for (int i = 0; i < n; i++) qv[i] = 0.6 * rand() / RAND_MAX - 0.3, vv[i] = 2.0 * rand() / RAND_MAX - 1.0;
  const double *pin[2] = {qv, vv};
  double *pout[1] = {r};
  eval(f, pin, pout);
  for (int i = 0; i < 3; i++) assert_true(fabs(r[i] - r[3 + i]) < 1e-12);
  assert_true(fabs(r[0]) + fabs(r[1]) + fabs(r[2]) > 1e-3);
  sx_func_free(f);
  sx_graph_free(gr);
  arena_free(&a);
  model_tree_free(t);
  osim_free(m);
}

static void test_coupler(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "models/Rajagopal2016.osim"));
  ModelTree *t = tree(m);
  int n = m->ncoords, ind = osim_find_coord(m, "knee_angle_r"), dep = osim_find_coord(m, "knee_angle_r_beta");
  assert_true(t->coupled[dep] >= 0 && t->coupled[ind] < 0);
  SxGraph *gr = sx_graph_new();
  Sx *q = calloc((size_t)n, sizeof(Sx)), *qd = calloc((size_t)n, sizeof(Sx)), *qdd = calloc((size_t)n, sizeof(Sx));
  for (int i = 0; i < n; i++) q[i] = sx_num(gr, 0.1 * i), qd[i] = sx_num(gr, 0.2), qdd[i] = sx_num(gr, -0.3 * i);
  model_couple(t, q, qd, qdd);
  double v;
  assert_true(sx_is_const(q[dep], &v) && fabs(v - 0.1 * ind) < 1e-15);
  assert_true(sx_is_const(qdd[dep], &v) && fabs(v + 0.3 * ind) < 1e-15);
  free(q), free(qd), free(qdd);
  sx_graph_free(gr);
  model_tree_free(t);
  osim_free(m);
}

/* ---- OpenSim inverse dynamics ---------------------------------------------------------- */
typedef struct { double rms, max; } Err2;

/* ID over IK frames with t in [t0, t1]; q from the IK file (optionally 6 Hz zero-phase
 * filtered), qd/qdd by quintic local polynomials; loads from an ExternalLoads file. */
static void id_vs_reference(const char *model, const char *ik_path, const char *loads_path, const char *ref_path,
                            double fc, double t0, double t1, double smooth, Err2 *e, int *ncoords) {
  OsimModel *m = load(model);
  ModelTree *t = tree(m);
  t->fn_smooth = smooth;
  HlError err;
  OsimExternalLoads *L = NULL;
  HlError oe;
  Table grf = {0};
  int nl = 0;
  ModelLoadSpec lb[8];
  if (loads_path) {
    assert_int_equal(osim_loads_read_file(loads_path, &L, &oe), 0);
    assert_int_equal(table_read(L->datafile_path, &grf), 0);
    nl = L->nforces;
    for (int i = 0; i < nl; i++)
      lb[i] = (ModelLoadSpec){osim_find_body(m, L->forces[i].body), osim_find_body(m, L->forces[i].force_frame),
                              osim_find_body(m, L->forces[i].point_frame)};
  }
  SxFunc *f = model_id_func_new(t, nl, lb, &err);
  if (!f) fail_msg("%s", err.msg);
  Table ik, ref;
  assert_int_equal(table_read(ik_path, &ik), 0);
  assert_int_equal(table_read(ref_path, &ref), 0);
  int n = ik.nrows, nq = m->ncoords;
  double *tt = malloc((size_t)n * sizeof *tt), *y = malloc((size_t)n * sizeof *y);
  double *Q = malloc((size_t)(n * nq) * sizeof *Q), *QD = malloc((size_t)(n * nq) * sizeof *Q), *QDD = malloc((size_t)(n * nq) * sizeof *Q);
  for (int r = 0; r < n; r++) tt[r] = table_at(&ik, r, 0);
  for (int c = 0; c < nq; c++) {
    int col = table_col(&ik, m->coords[c].name);
    assert_true(col > 0);
    double s = (ik.in_degrees && m->coords[c].motion == OSIM_MOTION_ROTATIONAL) ? M_PI / 180 : 1;
    for (int r = 0; r < n; r++) y[r] = table_at(&ik, r, col) * s;
    if (fc > 0) lowpass3_zero_phase(y, n, (n - 1) / (tt[n - 1] - tt[0]), fc);
    for (int r = 0; r < n; r++) {
      Q[r * nq + c] = y[r];
      deriv_poly(tt, y, n, r, &QD[r * nq + c], &QDD[r * nq + c]);
    }
  }
  for (int c = 0; c < nq; c++) e[c].rms = e[c].max = 0;
  int cnt = 0;
  double tau[64], loads[72];
  for (int r = 0; r < n; r++) {
    if (tt[r] < t0 - 1e-9 || tt[r] > t1 + 1e-9) continue;
    for (int i = 0; i < nl; i++) {
      const OsimExternalForce *x = &L->forces[i];
      const char *ids[3] = {x->point_id, x->force_id, x->torque_id};
      for (int part = 0; part < 3; part++)
        for (int j = 0; j < 3; j++) {
          char nm[160];
          snprintf(nm, sizeof nm, "%s%c", ids[part] ? ids[part] : "", 'x' + j);
          int col = ids[part] && *ids[part] ? table_col(&grf, nm) : -1;
          loads[9 * i + 3 * part + j] = col > 0 ? table_interp(&grf, col, tt[r]) : 0.0;
        }
    }
    id_eval(f, Q + r * nq, QD + r * nq, QDD + r * nq, m->gravity, loads, tau, NULL);
    for (int c = 0; c < nq; c++) {
      char nm[160];
      snprintf(nm, sizeof nm, "%s_%s", m->coords[c].name, m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? "force" : "moment");
      int col = table_col(&ref, nm);
      assert_true(col > 0);
      double d = tau[c] - table_interp(&ref, col, tt[r]);
      e[c].rms += d * d;
      e[c].max = fmax(e[c].max, fabs(d));
    }
    cnt++;
  }
  for (int c = 0; c < nq; c++) e[c].rms = sqrt(e[c].rms / cnt);
  *ncoords = nq;
  for (int c = 0; c < nq; c++) print_message("  %-20s rms %.4f max %.4f\n", m->coords[c].name, e[c].rms, e[c].max);
  free(tt), free(y), free(Q), free(QD), free(QDD);
  table_free(&ik);
  table_free(&ref);
  table_free(&grf);
  osim_loads_free(L);
  sx_func_free(f);
  model_tree_free(t);
  osim_free(m);
}

static void test_case05_arm26_id_unfiltered(void **state) {
  (void)state;
  Err2 e[4];
  int n;
  print_message("case 05 unfiltered ID, 0.025-0.975 s (interior):\n");
  id_vs_reference(oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26.osim"), oracle_file(ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot"),
                  NULL, oracle_file(ORACLE "05_arm26_elbow_flex/reference/ID/UnfilteredResults/arm26_InverseDynamics.sto"), -1, 0.025, 0.975, 0, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.01 && e[c].max < 0.05);
  print_message("case 05 unfiltered ID, whole 0-1 s:\n");
  id_vs_reference(oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26_v40000.osim"), oracle_file(ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot"),
                  NULL, oracle_file(ORACLE "05_arm26_elbow_flex/reference/ID/UnfilteredResults/arm26_InverseDynamics.sto"), -1, 0, 1, 0, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.05 && e[c].max < 0.3);
}

static void test_case05_arm26_id_filtered(void **state) {
  (void)state;
  Err2 e[4];
  int n;
  print_message("case 05 filtered (6 Hz) ID, 0.05-0.95 s:\n");
  id_vs_reference(oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26.osim"), oracle_file(ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot"),
                  NULL, oracle_file(ORACLE "05_arm26_elbow_flex/reference/ID/FilteredResults/arm26_InverseDynamics.sto"), 6.0, 0.05, 0.95, 0, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.002 && e[c].max < 0.005);
}

static void test_case01_gait_id(void **state) {
  (void)state;
  Err2 e[16];
  int n;
  print_message("case 01 ID (6 Hz filter here, two GRFs), 0.1-2.4 s:\n");
  id_vs_reference(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01.osim"), oracle_file(ORACLE "01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot"),
                  oracle_file(ORACLE "01_gait10dof18musc_walk/input/subject01_walk_grf.xml"),
                  oracle_file(ORACLE "01_gait10dof18musc_walk/reference/ID/subject01_walk_ID.sto"), 6.0, 0.1, 2.4, 0, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.02 && e[c].max < 0.05); /* goal: RMS < 0.5 N m */
  /* the knee splines smoothed as the tracking does (TRACK_FN_SMOOTH = 0.005 rad); the walk
   * crosses several of their knots (-10, -20, -40 deg) */
  print_message("the same with the knee splines smoothed over 0.005 rad:\n");
  id_vs_reference(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01.osim"), oracle_file(ORACLE "01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot"),
                  oracle_file(ORACLE "01_gait10dof18musc_walk/input/subject01_walk_grf.xml"),
                  oracle_file(ORACLE "01_gait10dof18musc_walk/reference/ID/subject01_walk_ID.sto"), 6.0, 0.1, 2.4, 0.005, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.02 && e[c].max < 0.05);
}


/* ---- case 01: markers ------------------------------------------------------------------ */
/* Marker positions of the model at OpenSim's IK solution against the .trc: the per-frame
 * marker RMS and worst marker of OpenSim's IK log (frame 1: RMS 0.0243811, max 0.0655043 at
 * R.Acromium; frame 2: 0.0247903, 0.0642055 at L.Acromium), over the setup's applied tasks. */
static void test_case01_ik_marker_errors(void **state) {
  (void)state;
  const char *dir = oracle_file(ORACLE "01_gait10dof18musc_walk/");
  char path[512];
  snprintf(path, sizeof path, "%ssetup/walk_Setup_IK.xml", dir);
  xmlDoc *doc = xmlReadFile(path, NULL, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
  assert_non_null(doc);
  char *task[64];
  int ntask = 0;
  /* flat scan of IKMarkerTask elements with <apply>true</apply> */
  xmlNode *cur = xmlDocGetRootElement(doc);
  while (cur) {
    if (cur->type == XML_ELEMENT_NODE && !strcmp((const char *)cur->name, "IKMarkerTask")) {
      int apply = 0;
      for (xmlNode *c = cur->children; c; c = c->next)
        if (c->type == XML_ELEMENT_NODE && !strcmp((const char *)c->name, "apply")) {
          xmlChar *v = xmlNodeGetContent(c);
          apply = strstr((const char *)v, "true") != NULL;
          xmlFree(v);
        }
      xmlChar *nm = xmlGetProp(cur, (const xmlChar *)"name");
      if (apply && ntask < 64) task[ntask++] = strdup((const char *)nm);
      xmlFree(nm);
    }
    if (cur->children) cur = cur->children;
    else {
      while (cur && !cur->next) cur = cur->parent;
      if (cur) cur = cur->next;
    }
  }
  xmlFreeDoc(doc);
  assert_int_equal(ntask, 31);
  const char *models[2] = {"model/subject01.osim", "model/subject01_v40000.osim"};
  DataTable *trc = NULL;
  HlError de;
  snprintf(path, sizeof path, "%sinput/subject01_walk.trc", dir);
  if (data_table_read(path, NULL, &trc, &de)) fail_msg("%s", de.msg);
  Table ik;
  snprintf(path, sizeof path, "%sreference/IK/subject01_walk_IK.mot", dir);
  assert_int_equal(table_read(path, &ik), 0);
  for (int mi = 0; mi < 2; mi++) {
    snprintf(path, sizeof path, "%s%s", dir, models[mi]);
    OsimModel *m = load(path);
    ModelTree *t = tree(m);
    int bodies[64];
    double pts[192];
    for (int i = 0; i < ntask; i++) {
      int k = -1;
      for (int j = 0; j < m->nmarkers; j++)
        if (!strcmp(m->markers[j].name, task[i])) k = j;
      assert_true(k >= 0);
      bodies[i] = m->markers[k].body;
      memcpy(pts + 3 * i, m->markers[k].location, 3 * sizeof(double));
    }
    HlError err;
    SxFunc *f = model_station_func_new(t, ntask, bodies, pts, &err);
    if (!f) fail_msg("%s", err.msg);
    double want_rms[2] = {0.0243811, 0.0247903}, want_max[2] = {0.0655043, 0.0642055};
    const char *want_at[2] = {"R.Acromium", "L.Acromium"};
    for (int fr = 1; fr <= 2; fr++) {
      double q[16], x[192];
      for (int c = 0; c < m->ncoords; c++) {
        double v = table_at(&ik, fr, table_col(&ik, m->coords[c].name));
        q[c] = m->coords[c].motion == OSIM_MOTION_ROTATIONAL ? v * M_PI / 180 : v;
      }
      const double *pin[3] = {q, NULL, NULL};
      double *pout[3] = {x, NULL, NULL};
      eval(f, pin, pout);
      double ss = 0, mx = 0;
      int at = -1;
      for (int i = 0; i < ntask; i++) {
        char nm[3][80];
        double e2 = 0;
        for (int a = 0; a < 3; a++) {
          snprintf(nm[a], sizeof nm[a], "%s_%c", task[i], 'x' + a);
          long col = data_table_find(trc, nm[a]);
          assert_true(col >= 0);
          double d = x[3 * i + a] - data_table_col(trc, (size_t)col)[fr];
          e2 += d * d;
        }
        ss += e2;
        if (sqrt(e2) > mx) mx = sqrt(e2), at = i;
      }
      double rms = sqrt(ss / ntask);
      print_message("%s frame %d: marker RMS %.7f m, max %.7f m (%s)\n", models[mi], fr, rms, mx, task[at]);
      assert_true(fabs(rms - want_rms[fr - 1]) < 2e-7 && fabs(mx - want_max[fr - 1]) < 3e-7); /* log: 6 digits */
      assert_string_equal(task[at], want_at[fr - 1]);
    }
    sx_func_free(f);
    model_tree_free(t);
    osim_free(m);
  }
  for (int i = 0; i < ntask; i++) free(task[i]);
  table_free(&ik);
  data_table_free(trc);
}

/* ---- case 04: station kinematics of the full-body model through muscle path lengths ---- */
/* For the 38 muscles without wrapping, straight-line path lengths from the model's station
 * positions, and moment arms -dL/dq from the station Jacobians (knee_angle_r together with
 * its coupled knee_angle_r_beta), against OpenSim's MuscleAnalysis (CMC states, 456 rows). */
static void test_case04_path_lengths_and_moment_arms(void **state) {
  (void)state;
  const char *dir = oracle_file(ORACLE "04_rajagopal2015_run_muscle_geometry/");
  char path[512];
  snprintf(path, sizeof path, "%smodel/subject01_RRA_Adjusted.osim", dir);
  OsimModel *m = load(path);
  ModelTree *t = tree(m);
  HlError err;
  int n = m->ncoords;
  SxGraph *g = sx_graph_new();
  Arena a;
  arena_init(&a);
  Sx *q = arena_alloc(&a, (size_t)n * sizeof(Sx));
  sx_sym_vec(g, "q", (uint32_t)n, q);
  ModelKin k;
  assert_int_equal(model_kin(t, g, q, NULL, NULL, &a, &k, &err), 0);
  const char *macoord[3] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
  int mc[3], beta = osim_find_coord(m, "knee_angle_r_beta");
  for (int i = 0; i < 3; i++) mc[i] = osim_find_coord(m, macoord[i]);
  int nmus = 0, *mus = arena_alloc(&a, (size_t)m->nmuscles * sizeof(int));
  Sx *out = arena_alloc(&a, (size_t)m->nmuscles * 4 * sizeof(Sx));
  Sx *J = arena_alloc(&a, 2 * 3 * (size_t)n * sizeof(Sx));
  for (int i = 0; i < m->nmuscles; i++) {
    const OsimMuscle *mu = &m->muscles[i];
    if (mu->nwraps) continue;
    Sx L = sx_num(g, 0.0), dL[3] = {L, L, L};
    for (int p = 0; p + 1 < mu->npoints; p++) {
      const OsimPathPoint *A = &m->points[mu->first_point + p], *B = &m->points[mu->first_point + p + 1];
      assert_int_equal(A->kind, OSIM_POINT_FIXED);
      SxV3 la = sx_v3_num(g, A->location[0], A->location[1], A->location[2]);
      SxV3 lb = sx_v3_num(g, B->location[0], B->location[1], B->location[2]);
      SxV3 d = sx_v3_sub(model_station_pos(&k, B->body, lb), model_station_pos(&k, A->body, la));
      Sx len = sx_v3_norm(d);
      L = sx_add(L, len);
      model_station_jac(&k, A->body, la, J);
      model_station_jac(&k, B->body, lb, J + 3 * n);
      for (int c = 0; c < 3; c++) {
        int cs[2] = {mc[c], c == 1 ? beta : -1};
        for (int h = 0; h < 2; h++) {
          if (cs[h] < 0) continue;
          int col = cs[h];
          SxV3 dj = sx_v3(sx_sub(J[3 * n + col], J[col]), sx_sub(J[3 * n + n + col], J[n + col]),
                          sx_sub(J[3 * n + 2 * n + col], J[2 * n + col]));
          dL[c] = sx_add(dL[c], sx_div(sx_v3_dot(d, dj), len));
        }
      }
    }
    out[4 * nmus] = L;
    for (int c = 0; c < 3; c++) out[4 * nmus + 1 + c] = sx_neg(dL[c]);
    mus[nmus++] = i;
  }
  assert_int_equal(nmus, 38);
  SxVec in = {"q", (uint32_t)n, q}, ov = {"geometry", (uint32_t)(4 * nmus), out};
  HlError se;
  SxFunc *f = sx_func_new("paths", 1, &in, 1, &ov, &se);
  if (!f) fail_msg("%s", se.msg);
  Table st, ref[4];
  snprintf(path, sizeof path, "%sinput/cmc_states.sto", dir);
  assert_int_equal(table_read(path, &st), 0);
  const char *rf[4] = {"Length", "MomentArm_hip_flexion_r", "MomentArm_knee_angle_r", "MomentArm_ankle_angle_r"};
  for (int i = 0; i < 4; i++) {
    snprintf(path, sizeof path, "%sreference/cmc_MuscleAnalysis_%s.sto", dir, rf[i]);
    assert_int_equal(table_read(path, &ref[i]), 0);
    assert_int_equal(ref[i].nrows, st.nrows);
  }
  int *qcol = arena_alloc(&a, (size_t)n * sizeof(int));
  for (int c = 0; c < n; c++) {
    char nm[256];
    snprintf(nm, sizeof nm, "%s/%s/value", m->joints[m->coords[c].joint].name, m->coords[c].name);
    qcol[c] = table_col(&st, nm);
    assert_true(qcol[c] > 0);
  }
  double *qv = arena_alloc(&a, (size_t)n * sizeof(double)), *res = arena_alloc(&a, (size_t)(4 * nmus) * sizeof(double));
  double emax[4] = {0};
  double *w = malloc(sx_func_work(f) * sizeof *w);
  for (int r = 0; r < st.nrows; r++) {
    for (int c = 0; c < n; c++) qv[c] = table_at(&st, r, qcol[c]);
    const double *pin[1] = {qv};
    double *pout[1] = {res};
    sx_func_eval(f, pin, pout, w);
    for (int i = 0; i < nmus; i++)
      for (int v = 0; v < 4; v++) {
        int col = table_col(&ref[v], m->muscles[mus[i]].name);
        emax[v] = fmax(emax[v], fabs(res[4 * i + v] - table_at(&ref[v], r, col)));
      }
  }
  free(w);
  print_message("case 04, 38 unwrapped muscles x %d rows: max |dL| %.2e m; moment arms hip %.2e, knee %.2e, ankle %.2e m\n",
                st.nrows, emax[0], emax[1], emax[2], emax[3]);
  assert_true(emax[0] < 1e-7); /* MANIFEST: 1e-7 m (files print 8 decimals) */
  for (int v = 1; v < 4; v++) assert_true(emax[v] < 1e-6);
  for (int i = 0; i < 4; i++) table_free(&ref[i]);
  table_free(&st);
  sx_func_free(f);
  sx_graph_free(g);
  arena_free(&a);
  model_tree_free(t);
  osim_free(m);
}

/* ---- case 03: joint reactions ---------------------------------------------------------- */
static double cval(Sx x) {
  double v = NAN;
  if (!sx_is_const(x, &v)) fail_msg("expected a constant expression");
  return v;
}

/* Muscle tensions as point forces along straight-line paths (gait2392 has no wrap objects):
 * each active path point gets F times the unit vectors towards its neighbours. */
static int muscle_loads(const OsimModel *m, const ModelKin *k, const double *q, const Table *so, int row,
                        ModelLoad *out) {
  SxGraph *g = k->g;
  int n = 0;
  for (int i = 0; i < m->nmuscles; i++) {
    const OsimMuscle *mu = &m->muscles[i];
    int col = table_col(so, mu->name);
    assert_true(col > 0);
    double F = table_at(so, row, col);
    SxV3 P[64];
    int B[64], np = 0;
    for (int p = 0; p < mu->npoints; p++) {
      const OsimPathPoint *pt = &m->points[mu->first_point + p];
      if (pt->kind == OSIM_POINT_CONDITIONAL && (q[pt->coord] < pt->range[0] || q[pt->coord] > pt->range[1])) continue;
      double loc[3] = {pt->location[0], pt->location[1], pt->location[2]};
      if (pt->kind == OSIM_POINT_MOVING)
        for (int a = 0; a < 3; a++)
          if (pt->moving_fn[a]) loc[a] = osim_function_eval(pt->moving_fn[a], q[pt->moving_coord[a]], NULL, NULL);
      P[np] = model_station_pos(k, pt->body, sx_v3_num(g, loc[0], loc[1], loc[2]));
      B[np++] = pt->body;
    }
    model_path_loads(g, np, B, P, sx_num(g, F), out + n);
    n += np;
  }
  return n;
}

/* JointReaction of case 03: q, qd, qdd from quintic interpolating splines of the 1 kHz
 * kinematics (OpenSim derived the accelerations by forward dynamics instead), the SO muscle
 * and residual forces of the reference, GRF with the setup's torque mapping. */
static void test_case03_joint_reactions(void **state) {
  (void)state;
  const char *dir = oracle_file(ORACLE "03_joint_reaction_gait2392/");
  char path[512];
  snprintf(path, sizeof path, "%smodel/subject01_simbody_adjusted_StaticOp_v40000.osim", dir);
  OsimModel *m = load(path);
  ModelTree *t = tree(m);
  int n = m->ncoords;
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  DataTable *kin = NULL, *grf = NULL;
  HlError de;
  snprintf(path, sizeof path, "%sinput/subject01_walk1_Kinematics.sto", dir);
  if (data_table_read(path, &ro, &kin, &de)) fail_msg("%s", de.msg);
  DataSpline **ks = calloc((size_t)n, sizeof *ks);
  double *scale = calloc((size_t)n, sizeof *scale);
  for (int c = 0; c < n; c++) {
    long col = data_table_find(kin, m->coords[c].name);
    assert_true(col >= 0);
    scale[c] = m->coords[c].motion == OSIM_MOTION_ROTATIONAL ? M_PI / 180 : 1.0;
    assert_int_equal(data_gcvspl(kin->time, data_table_col(kin, (size_t)col), NULL, kin->nrows, 3, DATA_GCV_INTERP, 0, &ks[c], NULL), 0);
  }
  OsimExternalLoads *L = NULL;
  HlError oe;
  snprintf(path, sizeof path, "%sinput/foot_floor_loads.xml", dir);
  assert_int_equal(osim_loads_read_file(path, &L, &oe), 0);
  if (data_table_read(L->datafile_path, &ro, &grf, &de)) fail_msg("%s", de.msg);
  const char *gn[18];
  for (int i = 0; i < 2; i++) {
    const char *ids[3] = {L->forces[i].point_id, L->forces[i].force_id, L->forces[i].torque_id};
    for (int part = 0; part < 3; part++)
      for (int a = 0; a < 3; a++) {
        char nm[128];
        snprintf(nm, sizeof nm, "%s%c", ids[part], 'x' + a);
        long c = data_table_find(grf, nm);
        assert_true(c >= 0);
        gn[9 * i + 3 * part + a] = grf->names[c];
      }
  }
  DataPipeline pipe;
  data_pipeline_named("opensim", &pipe);
  DataReference *gref = NULL;
  if (data_reference_build(grf, gn, 18, DATA_ROLE_FORCES, &pipe, 0, &gref, &de)) fail_msg("%s", de.msg);
  Table so, ref;
  snprintf(path, sizeof path, "%sreference/subject01_StaticOptimization_force.sto", dir);
  assert_int_equal(table_read(path, &so), 0);
  snprintf(path, sizeof path, "%sreference/subject01_JointReaction_ReactionLoads.sto", dir);
  assert_int_equal(table_read(path, &ref), 0);
  int pelvis = osim_find_body(m, "pelvis"), femur = osim_find_body(m, "femur_r");
  int jp = osim_find_joint(m, "ground_pelvis"), jh = osim_find_joint(m, "hip_r");
  const char *cols[3] = {"ground_pelvis_on_pelvis_in_ground_f", "hip_r_on_femur_r_in_femur_r_f", "hip_r_on_pelvis_in_femur_r_f"};
  double se[3][3] = {{0}}, mx[3][3] = {{0}}, peak = 0, mmax = 0, pmax = 0;
  ModelLoad *loads = calloc(1024, sizeof *loads);
  int rows = 0;
  for (int r = 0; r < ref.nrows; r++) {
    double tm = table_at(&ref, r, 0);
    int sr = -1;
    for (int i = 0; i < so.nrows; i++)
      if (fabs(table_at(&so, i, 0) - tm) < 1e-6) sr = i;
    assert_true(sr >= 0);
    SxGraph *g = sx_graph_new();
    Arena a;
    arena_init(&a);
    Sx *q = arena_alloc(&a, 3 * (size_t)n * sizeof(Sx)), *qd = q + n, *qdd = q + 2 * n;
    double qv[64];
    for (int c = 0; c < n; c++) {
      double d[3];
      data_spline_eval(ks[c], tm, 2, d);
      qv[c] = d[0] * scale[c];
      q[c] = sx_num(g, qv[c]), qd[c] = sx_num(g, d[1] * scale[c]), qdd[c] = sx_num(g, d[2] * scale[c]);
    }
    ModelKin k;
    HlError err;
    assert_int_equal(model_kin(t, g, q, qd, qdd, &a, &k, &err), 0);
    int nl = muscle_loads(m, &k, qv, &so, sr, loads);
    for (int i = 0; i < 2; i++) { /* GRF: point, force, torque in ground */
      double v[9];
      for (int c = 0; c < 9; c++) data_reference_eval(gref, (size_t)(9 * i + c), tm, 0, &v[c]);
      loads[nl].body = osim_find_body(m, L->forces[i].body);
      loads[nl].point = sx_v3_num(g, v[0], v[1], v[2]);
      loads[nl].force = sx_v3_num(g, v[3], v[4], v[5]);
      loads[nl].torque = sx_v3_num(g, v[6], v[7], v[8]);
      nl++;
    }
    /* residual actuators: forces along -x, -y, -z of ground at (-0.0724376, 0, 0) in the pelvis,
     * torques about -x, -y, -z (control x optimal force 1, directions of the setup's file) */
    double F[3], M[3];
    for (int a = 0; a < 3; a++) {
      char nm[3] = {'F', (char)('X' + a), 0}, nt[3] = {'M', (char)('X' + a), 0};
      F[a] = -table_at(&so, sr, table_col(&so, nm));
      M[a] = -table_at(&so, sr, table_col(&so, nt));
    }
    loads[nl].body = pelvis;
    loads[nl].point = model_station_pos(&k, pelvis, sx_v3_num(g, -0.0724376, 0, 0));
    loads[nl].force = sx_v3_num(g, F[0], F[1], F[2]);
    loads[nl].torque = sx_v3_num(g, M[0], M[1], M[2]);
    nl++;
    Sx tau[64];
    ModelWrench *w = arena_alloc(&a, (size_t)m->njoints * sizeof *w);
    assert_int_equal(model_id(&k, sx_v3_num(g, m->gravity[0], m->gravity[1], m->gravity[2]), nl, loads, tau, w, &err), 0);
    SxV3 f[3], mo, p;
    model_reaction(&k, w, jp, 1, 0, &f[0], &mo, &p);
    model_reaction(&k, w, jh, 1, femur, &f[1], &mo, &p);
    for (int a = 0; a < 3; a++) { /* hip moment (reference ~0) and joint centre in the femur (0) */
      char nm[96];
      snprintf(nm, sizeof nm, "hip_r_on_femur_r_in_femur_r_m%c", 'x' + a);
      double mv[3] = {cval(mo.x), cval(mo.y), cval(mo.z)}, pv[3] = {cval(p.x), cval(p.y), cval(p.z)};
      mmax = fmax(mmax, fabs(mv[a] - table_at(&ref, r, table_col(&ref, nm))));
      pmax = fmax(pmax, fabs(pv[a]));
    }
    model_reaction(&k, w, jh, 0, femur, &f[2], &mo, &p);
    for (int j = 0; j < 3; j++) {
      double got[3] = {cval(f[j].x), cval(f[j].y), cval(f[j].z)};
      for (int a = 0; a < 3; a++) {
        char nm[96];
        snprintf(nm, sizeof nm, "%s%c", cols[j], 'x' + a);
        double want = table_at(&ref, r, table_col(&ref, nm)), d = got[a] - want;
        se[j][a] += d * d;
        mx[j][a] = fmax(mx[j][a], fabs(d));
        if (j == 1) peak = fmax(peak, fabs(want));
      }
    }
    rows++;
    arena_free(&a);
    sx_graph_free(g);
  }
  print_message("case 03 joint reactions over %d rows (hip force peak %.1f N):\n", rows, peak);
  for (int j = 0; j < 3; j++)
    for (int a = 0; a < 3; a++)
      print_message("  %s%c rms %.3f N max %.3f N\n", cols[j], 'x' + a, sqrt(se[j][a] / rows), mx[j][a]);
  print_message("  hip_r_on_femur_r moment: max |diff| %.3f N m; joint centre |p| max %.1e m\n", mmax, pmax);
  for (int j = 0; j < 3; j++)
    for (int a = 0; a < 3; a++) assert_true(mx[j][a] < (j == 0 ? 3.0 : 0.5)); /* MANIFEST: 0.5 N with SO forces given */
  assert_true(mmax < 0.5 && pmax < 1e-12);
  free(loads);
  for (int c = 0; c < n; c++) data_spline_free(ks[c]);
  free(ks), free(scale);
  table_free(&so), table_free(&ref);
  data_reference_free(gref);
  data_table_free(kin), data_table_free(grf);
  osim_loads_free(L);
  model_tree_free(t);
  osim_free(m);
}

/* Path loads: tension along the segments, zero-length segments give no force, the loads of a
 * path between two points of one body cancel. */
static void test_path_loads(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  SxV3 x[4] = {sx_v3_num(g, 0, 0, 0), sx_v3_num(g, 3, 4, 0), sx_v3_num(g, 3, 4, 0), sx_v3_num(g, 3, 4, 2)};
  int b[4] = {1, 2, 2, 3};
  ModelLoad L[4];
  model_path_loads(g, 4, b, x, sx_num(g, 10.0), L);
  double want[4][3] = {{6, 8, 0}, {-6, -8, 0}, {0, 0, 10}, {0, 0, -10}};
  for (int i = 0; i < 4; i++) {
    double v[3] = {cval(L[i].force.x), cval(L[i].force.y), cval(L[i].force.z)};
    for (int a = 0; a < 3; a++) assert_true(fabs(v[a] - want[i][a]) < 1e-12);
    assert_int_equal(L[i].body, b[i]);
  }
  sx_graph_free(g);
}

static void test_tree_allocation_failures(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "models/Rajagopal2016.osim"));
  int ok = 0;
  for (long k = 1; k < 20 && !ok; k++) {
    ModelTree *t = NULL;
    HlError err;
    hl_alloc_fail_at(k);
    int st = model_tree_new(m, &t, &err);
    hl_alloc_fail_at(0);
    if (st == 0) ok = 1;
    else assert_int_equal(st, HL_ERR_NOMEM);
    model_tree_free(t);
  }
  assert_true(ok);
  osim_free(m);
}

/* Euler angles back from the body rotation the kinematics build: a Gimbal body without offsets
 * has its three coordinates as angles (middle angle within +-1.5 rad). */
static void test_euler_xyz(void **state) {
  (void)state;
  const char *x =
      "<OpenSimDocument Version=\"40000\"><Model name=\"g\"><Ground name=\"ground\"/><BodySet><objects>"
      "<Body name=\"b\"><mass>1</mass></Body></objects></BodySet><JointSet><objects><GimbalJoint name=\"j\">"
      "<socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>"
      "<coordinates><Coordinate name=\"a\"/><Coordinate name=\"b\"/><Coordinate name=\"c\"/></coordinates>"
      "</GimbalJoint></objects></JointSet></Model></OpenSimDocument>";
  OsimModel *m = load_mem(x);
  ModelTree *t = tree(m);
  srand(9);
  for (int trial = 0; trial < 30; trial++) {
    SxGraph *g = sx_graph_new();
    Arena a;
    arena_init(&a);
    double qv[3] = {6.0 * rand() / RAND_MAX - 3.0, 3.0 * rand() / RAND_MAX - 1.5, 6.0 * rand() / RAND_MAX - 3.0};
    Sx q[3] = {sx_num(g, qv[0]), sx_num(g, qv[1]), sx_num(g, qv[2])}, e[3];
    ModelKin k;
    HlError err;
    assert_int_equal(model_kin(t, g, q, NULL, NULL, &a, &k, &err), 0);
    model_euler_xyz(k.body[1].R, e);
    for (int i = 0; i < 3; i++) assert_true(fabs(cval(e[i]) - qv[i]) < 1e-12);
    arena_free(&a);
    sx_graph_free(g);
  }
  model_tree_free(t);
  osim_free(m);
}

static void test_id_graph_build_time(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "models/Rajagopal2016.osim"));
  ModelTree *t = tree(m);
  HlError err;
  ModelLoadSpec lb[2] = {{osim_find_body(m, "calcn_r"), 0, 0}, {osim_find_body(m, "calcn_l"), 0, 0}};
  struct timespec a, b;
  clock_gettime(CLOCK_MONOTONIC, &a);
  SxFunc *f = model_id_func_new(t, 2, lb, &err);
  clock_gettime(CLOCK_MONOTONIC, &b);
  if (!f) fail_msg("%s", err.msg);
  double ms = (b.tv_sec - a.tv_sec) * 1e3 + (b.tv_nsec - a.tv_nsec) * 1e-6;
  print_message("39-dof ID function: %u instructions, built in %.1f ms (this build)\n", sx_func_n_instr(f), ms);
  sx_func_free(f);
  model_tree_free(t);
  osim_free(m);
}


/* ---- the tree from the joint graph (reversed joints) ------------------------------------ */
#define TREE_MODELS "tests/models/"

static double urand(double lo, double hi) { return lo + (hi - lo) * rand() / RAND_MAX; }

/* Everything a model computes at (q, qd, qdd) with one load on `load_body`: three stations per
 * body (named in `bodies`) moved with it, both joint-frame origins of every joint (named in
 * `joints`), tau (coordinates by name) and every joint's reaction on its written child. */
typedef struct {
  double st[4][3][9];  /* body, station, pos vel acc */
  double origin[5][2][3]; /* joint, F/M origin, ground */
  double tau[8];
  double react[5][6];  /* joint: f on the written child, moment about its M origin (ground) */
  int parent_name_of[5]; /* the written parent, as an index in `bodies` (-1: ground) */
} TreeEval;

static void tree_eval(const char *path, const char *const *bodies, int nb, const char *const *joints, int nj,
                      const char *const *coords, int nc, const char *load_body, const double *q,
                      const double *qd, const double *qdd, TreeEval *o) {
  OsimModel *m = load(path);
  ModelTree *t = tree(m);
  HlError err;
  int ns = 3 * nb + 2 * nj, sb[32];
  double sp[96];
  for (int b = 0; b < nb; b++)
    for (int k = 0; k < 3; k++) {
      int bi = osim_find_body(m, bodies[b]);
      assert_true(bi > 0);
      sb[3 * b + k] = bi;
      for (int x = 0; x < 3; x++) sp[3 * (3 * b + k) + x] = m->bodies[bi].com[x] + (k == x ? 0.1 : 0.0);
    }
  for (int j = 0; j < nj; j++) {
    int ji = osim_find_joint(m, joints[j]);
    assert_true(ji >= 0);
    const OsimJoint *J = &m->joints[ji];
    int e = 3 * nb + 2 * j;
    sb[e] = J->parent, sb[e + 1] = J->child;
    memcpy(&sp[3 * e], J->in_parent.p, sizeof J->in_parent.p);
    memcpy(&sp[3 * (e + 1)], J->in_child.p, sizeof J->in_child.p);
    o->parent_name_of[j] = -1;
    for (int b = 0; b < nb; b++)
      if (strcmp(m->bodies[J->parent].name, bodies[b]) == 0) o->parent_name_of[j] = b;
  }
  /* the model's coordinates by name */
  double mq[16] = {0}, mqd[16] = {0}, mqdd[16] = {0};
  assert_int_equal(m->ncoords, nc);
  for (int c = 0; c < nc; c++) {
    int ci = osim_find_coord(m, coords[c]);
    assert_true(ci >= 0);
    mq[ci] = q[c], mqd[ci] = qd[c], mqdd[ci] = qdd[c];
  }
  SxFunc *sf = model_station_func_new(t, ns, sb, sp, &err);
  if (!sf) fail_msg("%s", err.msg);
  double pos[96], vel[96], acc[96];
  const double *pin[3] = {mq, mqd, mqdd};
  double *pout[3] = {pos, vel, acc};
  eval(sf, pin, pout);
  for (int b = 0; b < nb; b++)
    for (int k = 0; k < 3; k++)
      for (int x = 0; x < 3; x++) {
        int i = 3 * (3 * b + k) + x;
        o->st[b][k][x] = pos[i], o->st[b][k][3 + x] = vel[i], o->st[b][k][6 + x] = acc[i];
      }
  for (int j = 0; j < nj; j++)
    for (int x = 0; x < 3; x++) o->origin[j][0][x] = pos[3 * (3 * nb + 2 * j) + x], o->origin[j][1][x] = pos[3 * (3 * nb + 2 * j + 1) + x];
  ModelLoadSpec spec = {osim_find_body(m, load_body), 0, 0};
  SxFunc *f = model_id_func_new(t, 1, &spec, &err);
  if (!f) fail_msg("%s", err.msg);
  double loads[9] = {0.02, 0.45, 0.03, 40, 310, -25, 1.5, -2, 0.8}, tau[16], react[6 * 8];
  double g[3] = {0, -9.80665, 0};
  id_eval(f, mq, mqd, mqdd, g, loads, tau, react);
  for (int c = 0; c < nc; c++) o->tau[c] = tau[osim_find_coord(m, coords[c])];
  for (int j = 0; j < nj; j++) memcpy(o->react[j], &react[6 * osim_find_joint(m, joints[j])], 6 * sizeof(double));
  sx_func_free(f);
  sx_func_free(sf);
  model_tree_free(t);
  osim_free(m);
}

/* body-fixed X-Y-Z Euler angles to a row-major rotation matrix (osim.h's offset convention) */
static void euler_m(const double r[3], double M[9]) {
  double c1 = cos(r[0]), s1 = sin(r[0]), c2 = cos(r[1]), s2 = sin(r[1]), c3 = cos(r[2]), s3 = sin(r[2]);
  double e[9] = {c2 * c3, -c2 * s3, s2, c1 * s3 + s1 * s2 * c3, c1 * c3 - s1 * s2 * s3, -s1 * c2,
                 s1 * s3 - c1 * s2 * c3, s1 * c3 + c1 * s2 * s3, c1 * c2};
  memcpy(M, e, sizeof e);
}

static void cross3(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1], c[1] = a[2] * b[0] - a[0] * b[2], c[2] = a[0] * b[1] - a[1] * b[0];
}

/* Two spellings of one model (joints written either way) give the same station kinematics, the
 * same generalized forces and the same joint reactions: a joint written the other way round
 * reports the reaction on its own written child, which is the other spelling's reaction on the
 * parent: f' = -f, n' = -n - (o_M - o_F) x f. */
static double same_model(const char *a, const char *b, const char *const *bodies, int nb, const char *const *joints,
                         int nj, const char *const *coords, int nc) {
  double worst = 0;
  srand(21);
  for (int trial = 0; trial < 10; trial++) {
    double q[8], qd[8], qdd[8];
    for (int c = 0; c < nc; c++) q[c] = urand(-0.6, 0.6), qd[c] = urand(-2, 2), qdd[c] = urand(-8, 8);
    q[nc - 2] = urand(-2.2, 0.2); /* knee_angle, pf_angle last */
    static TreeEval A, B;
    tree_eval(a, bodies, nb, joints, nj, coords, nc, "tibia", q, qd, qdd, &A);
    tree_eval(b, bodies, nb, joints, nj, coords, nc, "tibia", q, qd, qdd, &B);
    for (int i = 0; i < nb; i++)
      for (int k = 0; k < 3; k++)
        for (int x = 0; x < 9; x++) {
          double d = fabs(A.st[i][k][x] - B.st[i][k][x]) / (1 + fabs(A.st[i][k][x]));
          worst = d > worst ? d : worst;
        }
    for (int c = 0; c < nc; c++) {
      double d = fabs(A.tau[c] - B.tau[c]) / (1 + fabs(A.tau[c]));
      worst = d > worst ? d : worst;
    }
    for (int j = 0; j < nj; j++) {
      double fb[3], nb3[3];
      if (A.parent_name_of[j] == B.parent_name_of[j]) {
        memcpy(fb, B.react[j], sizeof fb), memcpy(nb3, B.react[j] + 3, sizeof nb3);
      } else { /* B's joint is written the other way: its child is A's parent */
        double r[3], c[3];
        for (int x = 0; x < 3; x++) r[x] = B.origin[j][1][x] - B.origin[j][0][x];
        cross3(r, B.react[j], c);
        for (int x = 0; x < 3; x++) fb[x] = -B.react[j][x], nb3[x] = -B.react[j][3 + x] - c[x];
        for (int x = 0; x < 3; x++) { /* and A's F origin is B's M origin */
          double d = fabs(A.origin[j][0][x] - B.origin[j][1][x]);
          worst = d > worst ? d : worst;
        }
      }
      for (int x = 0; x < 3; x++) {
        double d1 = fabs(A.react[j][x] - fb[x]) / (1 + fabs(fb[x])), d2 = fabs(A.react[j][3 + x] - nb3[x]) / (1 + fabs(nb3[x]));
        worst = d1 > worst ? d1 : worst;
        worst = d2 > worst ? d2 : worst;
      }
    }
  }
  return worst;
}

static void test_reversed_knee_equals_forward(void **state) {
  (void)state;
  static const char *const bodies[] = {"femur", "tibia", "patella"};
  static const char *const joints[] = {"hip", "knee", "patellofemoral"};
  static const char *const coords[] = {"hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "pf_angle"};
  OsimModel *m = load(TREE_MODELS "knee_reversed.osim");
  int knee = osim_find_joint(m, "knee"), pf = osim_find_joint(m, "patellofemoral"), femur = osim_find_body(m, "femur");
  assert_true(m->joints[knee].reversed && m->joints[pf].reversed && !m->joints[osim_find_joint(m, "hip")].reversed);
  assert_int_equal(m->bodies[osim_find_body(m, "tibia")].parent, femur);
  assert_int_equal(m->bodies[osim_find_body(m, "tibia")].joint, knee);
  assert_int_equal(m->bodies[osim_find_body(m, "patella")].parent, femur);
  osim_free(m);
  double worst = same_model(TREE_MODELS "knee_forward.osim", TREE_MODELS "knee_reversed.osim", bodies, 3, joints, 3, coords, 5);
  print_message("reversed knee vs forward: worst relative difference %.2e (kinematics, tau, reactions)\n", worst);
  assert_true(worst < 1e-9);
}

/* A knee-implant model as published ones are written (the femoral component the child of three
 * joints) against the same model written from ground outwards. */
static void test_knee_implant_written_either_way(void **state) {
  (void)state;
  static const char *const bodies[] = {"femur", "femoral_component", "tibial_tray", "tibia"};
  static const char *const joints[] = {"hip", "femur_implant", "knee", "tibia_implant", "patellofemoral"};
  static const char *const coords[] = {"hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "pf_angle"};
  OsimModel *m = load(TREE_MODELS "knee_implant.osim");
  int fc = osim_find_body(m, "femoral_component"), n = 0;
  for (int j = 0; j < m->njoints; j++) n += m->joints[j].child == fc;
  assert_int_equal(n, 3);
  assert_int_equal(m->bodies[fc].joint, osim_find_joint(m, "femur_implant"));
  assert_true(m->joints[osim_find_joint(m, "tibia_implant")].reversed);
  assert_int_equal(m->bodies[osim_find_body(m, "tibia")].parent, osim_find_body(m, "tibial_tray"));
  ModelTree *t = tree(m);
  assert_true(t->coupled[osim_find_coord(m, "pf_angle")] >= 0);
  model_tree_free(t);
  osim_free(m);
  double worst = same_model(TREE_MODELS "knee_implant_forward.osim", TREE_MODELS "knee_implant.osim", bodies, 4, joints, 5, coords, 5);
  print_message("knee implant written as published vs forward: worst relative difference %.2e\n", worst);
  assert_true(worst < 1e-9);
}

/* A reversed joint whose inverse is no spatial transform (rotation plus in-plane translations):
 * the pose of the written child in the written parent is X_PF X_FM(q) X_CM^-1, composed here in
 * double from the file's functions; its ID balances energy (mass_matrix_and_energy_balance). */
static void test_reversed_translating_knee(void **state) {
  (void)state;
  const char *path = TREE_MODELS "knee_translating_reversed.osim";
  OsimModel *m = load(path);
  ModelTree *t = tree(m);
  int kj = osim_find_joint(m, "knee"), tib = osim_find_body(m, "tibia"), fem = osim_find_body(m, "femur");
  const OsimJoint *J = &m->joints[kj];
  assert_true(J->reversed && J->parent == tib && J->child == fem);
  srand(4);
  for (int trial = 0; trial < 10; trial++) {
    SxGraph *g = sx_graph_new();
    Arena a;
    arena_init(&a);
    double qv[5];
    for (int c = 0; c < 5; c++) qv[c] = urand(-1, 1);
    Sx q[5];
    for (int c = 0; c < 5; c++) q[c] = sx_num(g, qv[c]);
    ModelKin k;
    HlError err;
    assert_int_equal(model_kin(t, g, q, NULL, NULL, &a, &k, &err), 0);
    /* femur in tibia coordinates from the kinematics */
    double Rt[9], Rf[9], ot[3], of[3], Rrel[9], prel[3];
    const SxV3 *vt = &k.body[tib].o, *vf = &k.body[fem].o;
    ot[0] = cval(vt->x), ot[1] = cval(vt->y), ot[2] = cval(vt->z);
    of[0] = cval(vf->x), of[1] = cval(vf->y), of[2] = cval(vf->z);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) Rt[3 * i + j] = cval(k.body[tib].R.m[i][j]), Rf[3 * i + j] = cval(k.body[fem].R.m[i][j]);
    for (int i = 0; i < 3; i++) {
      prel[i] = 0;
      for (int j = 0; j < 3; j++) {
        Rrel[3 * i + j] = 0;
        for (int l = 0; l < 3; l++) Rrel[3 * i + j] += Rt[3 * l + i] * Rf[3 * l + j];
        prel[i] += Rt[3 * j + i] * (of[j] - ot[j]);
      }
    }
    /* the written transform by hand: X_PF [Rz(th), (tx, ty, 0)] X_CM^-1 */
    double th = qv[3], tx = osim_function_eval(J->axes[3].fn, qv[3], NULL, NULL),
           ty = osim_function_eval(J->axes[4].fn, qv[3], NULL, NULL);
    double E[9], C[9], Z[9] = {cos(th), -sin(th), 0, sin(th), cos(th), 0, 0, 0, 1}, EZ[9], R[9], p[3];
    euler_m(J->in_parent.r, E);
    euler_m(J->in_child.r, C);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        EZ[3 * i + j] = 0;
        for (int l = 0; l < 3; l++) EZ[3 * i + j] += E[3 * i + l] * Z[3 * l + j];
      }
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        R[3 * i + j] = 0;
        for (int l = 0; l < 3; l++) R[3 * i + j] += EZ[3 * i + l] * C[3 * j + l]; /* EZ C^T */
      }
    double tF[3] = {tx, ty, 0};
    for (int i = 0; i < 3; i++) {
      p[i] = J->in_parent.p[i];
      for (int l = 0; l < 3; l++) p[i] += E[3 * i + l] * tF[l] - R[3 * i + l] * J->in_child.p[l];
    }
    for (int i = 0; i < 9; i++) assert_true(fabs(R[i] - Rrel[i]) < 1e-12);
    for (int i = 0; i < 3; i++) assert_true(fabs(p[i] - prel[i]) < 1e-12);
    arena_free(&a);
    sx_graph_free(g);
  }
  model_tree_free(t);
  osim_free(m);
  mass_matrix_and_energy_balance(path);
  mass_matrix_and_energy_balance(TREE_MODELS "knee_implant.osim");
}

/* Station Jacobian times qd is the station velocity through reversed joints. */
static void test_station_jacobian_reversed(void **state) {
  (void)state;
  OsimModel *m = load(TREE_MODELS "knee_translating_reversed.osim");
  ModelTree *t = tree(m);
  HlError err;
  int n = m->ncoords;
  SxGraph *gr = sx_graph_new();
  Arena a;
  arena_init(&a);
  Sx q[8], qd[8], J[24], o[12];
  sx_sym_vec(gr, "q", (uint32_t)n, q);
  sx_sym_vec(gr, "qd", (uint32_t)n, qd);
  ModelKin k;
  assert_int_equal(model_kin(t, gr, q, qd, NULL, &a, &k, &err), 0);
  const char *names[2] = {"tibia", "patella"};
  for (int s = 0; s < 2; s++) {
    int body = osim_find_body(m, names[s]);
    SxV3 p = sx_v3_num(gr, 0.01, -0.08, 0.02);
    SxV3 v = model_station_vel(&k, body, p);
    model_station_jac(&k, body, p, J);
    o[6 * s] = v.x, o[6 * s + 1] = v.y, o[6 * s + 2] = v.z;
    for (int r = 0; r < 3; r++) o[6 * s + 3 + r] = sx_dot(gr, (uint32_t)n, J + r * n, qd);
  }
  SxVec in[2] = {{"q", (uint32_t)n, q}, {"qd", (uint32_t)n, qd}}, out = {"o", 12, o};
  HlError se;
  SxFunc *f = sx_func_new("jac", 2, in, 1, &out, &se);
  if (!f) fail_msg("%s", se.msg);
  double qv[8], vv[8], r[12];
  srand(12);
  for (int i = 0; i < n; i++) qv[i] = urand(-0.5, 0.5), vv[i] = urand(-1, 1);
  const double *pin[2] = {qv, vv};
  double *pout[1] = {r};
  eval(f, pin, pout);
  for (int s = 0; s < 2; s++) {
    for (int i = 0; i < 3; i++) assert_true(fabs(r[6 * s + i] - r[6 * s + 3 + i]) < 1e-12);
    assert_true(fabs(r[6 * s]) + fabs(r[6 * s + 1]) + fabs(r[6 * s + 2]) > 1e-3);
  }
  sx_func_free(f);
  sx_graph_free(gr);
  arena_free(&a);
  model_tree_free(t);
  osim_free(m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_fn_on_sx_matches_double),
    cmocka_unit_test(test_fn_smooth_knots),
    cmocka_unit_test(test_id_jacobian_across_knee_knot),
    cmocka_unit_test(test_case07_point_kinematics),
    cmocka_unit_test(test_double_pendulum_closed_form),
    cmocka_unit_test(test_free_body),
    cmocka_unit_test(test_builtin_joints_equal_custom),
    cmocka_unit_test(test_loads_in_body_frames),
    cmocka_unit_test(test_mass_matrix_and_energy_balance),
    cmocka_unit_test(test_station_jacobian),
    cmocka_unit_test(test_coupler),
    cmocka_unit_test(test_case05_arm26_id_unfiltered),
    cmocka_unit_test(test_case05_arm26_id_filtered),
    cmocka_unit_test(test_case01_gait_id),
    cmocka_unit_test(test_case01_ik_marker_errors),
    cmocka_unit_test(test_case04_path_lengths_and_moment_arms),
    cmocka_unit_test(test_case03_joint_reactions),
    cmocka_unit_test(test_path_loads),
    cmocka_unit_test(test_tree_allocation_failures),
    cmocka_unit_test(test_euler_xyz),
    cmocka_unit_test(test_id_graph_build_time),
    cmocka_unit_test(test_reversed_knee_equals_forward),
    cmocka_unit_test(test_knee_implant_written_either_way),
    cmocka_unit_test(test_reversed_translating_knee),
    cmocka_unit_test(test_station_jacobian_reversed),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
