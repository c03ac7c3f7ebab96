/* test_osim.c: the .osim / ExternalLoads reader and the OpenSim functions in double. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/data.h"
#include "hypoload/osim.h"

#define ORACLE ""

static OsimModel *load(const char *path) {
  OsimModel *m = NULL;
  HlError err;
  int st = osim_read_file(path, &m, &err);
  if (st != HL_OK) fail_msg("%s", err.msg);
  return m;
}

static int read_err(const char *xml, HlError *err) {
  OsimModel *m = NULL;
  int st = osim_read_memory(xml, strlen(xml), "t.osim", &m, err);
  osim_free(m);
  return st;
}

/* ---- functions ------------------------------------------------------------------------- */
static OsimFunction spline(Arena *a, OsimFunctionKind kind, int n, const double *x, const double *y) {
  OsimFunction f = {.kind = kind, .n = n, .x = (double *)x, .y = (double *)y};
  assert_int_equal(osim_function_fit(&f, a), HL_OK);
  return f;
}

/* FMM end conditions match third divided differences, so a cubic is reproduced exactly. */
static void test_simm_spline_reproduces_cubic(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  double x[7] = {-2.0, -1.3, -0.4, 0.0, 0.35, 1.1, 2.0}, y[7];
  for (int i = 0; i < 7; i++) y[i] = 0.3 * pow(x[i], 3) - 0.5 * x[i] * x[i] + 0.2 * x[i] - 1.0;
  OsimFunction f = spline(&a, OSIM_FN_SIMM_SPLINE, 7, x, y);
  for (double t = -2.0; t <= 2.0; t += 0.0137) {
    double d1, d2, v = osim_function_eval(&f, t, &d1, &d2);
    assert_true(fabs(v - (0.3 * t * t * t - 0.5 * t * t + 0.2 * t - 1.0)) < 1e-12);
    assert_true(fabs(d1 - (0.9 * t * t - t + 0.2)) < 1e-11);
    assert_true(fabs(d2 - (1.8 * t - 1.0)) < 1e-10);
  }
  /* linear extrapolation with the end slopes, f'' = 0 outside */
  double d1, d2, s0, s1;
  osim_function_eval(&f, -2.0, &s0, NULL);
  osim_function_eval(&f, 2.0, &s1, NULL);
  assert_true(fabs(osim_function_eval(&f, -3.0, &d1, &d2) - (y[0] - s0)) < 1e-12);
  assert_true(d1 == s0 && d2 == 0.0);
  assert_true(fabs(osim_function_eval(&f, 2.5, &d1, &d2) - (y[6] + 0.5 * s1)) < 1e-12);
  arena_free(&a);
}

/* Knot interpolation, C2 continuity at interior knots and f' against central differences on
 * the real knee spline of case 01 (tibia translation, 17 knots). */
static void test_simm_spline_knee_smoothness(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  double x[17] = {-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391, -0.349066,
                  -0.174533, 0, 0.00017453, 0.00034907, 0.0279253, 0.0872665, 0.174533, 2.0944};
  double y[17] = {0.0155805, 0.0179938, 0.0275081, 0.0296564, 0.0307615, 0.0365695, 0.0422074, 0.0450902,
                  0.048391, 0.0534299, 0.0617576, 0.0617669, 0.0617762, 0.0633083, 0.066994, 0.0733035,
                  0.0573481};
  OsimFunction f = spline(&a, OSIM_FN_SIMM_SPLINE, 17, x, y);
  for (int i = 0; i < 17; i++) assert_true(fabs(osim_function_eval(&f, x[i], NULL, NULL) - y[i]) < 1e-15);
  for (int i = 1; i < 16; i++) {
    double e = 1e-9, l1, r1, l2, r2;
    osim_function_eval(&f, x[i] - e, &l1, &l2);
    osim_function_eval(&f, x[i] + e, &r1, &r2);
    assert_true(fabs(l1 - r1) < 1e-5 * (1 + fabs(l1)));
    assert_true(fabs(l2 - r2) < 1e-3 * (1 + fabs(l2)));
  }
  for (double t = -2.3; t < 2.3; t += 0.05) {
    double h = 1e-6, d1, d2, g1, g2;
    osim_function_eval(&f, t, &d1, &d2);
    double fd = (osim_function_eval(&f, t + h, &g1, NULL) - osim_function_eval(&f, t - h, &g2, NULL)) / (2 * h);
    assert_true(fabs(fd - d1) < 1e-6);
    assert_true(fabs((g1 - g2) / (2 * h) - d2) < 1e-3 * (1 + fabs(d2)));
  }
  arena_free(&a);
}

static void test_natural_spline_and_piecewise_linear(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  double x[5] = {0, 1, 2.5, 3, 4}, y[5] = {1, -1, 0.5, 2, 0};
  OsimFunction f = spline(&a, OSIM_FN_NATURAL_SPLINE, 5, x, y);
  double d2;
  for (int i = 0; i < 5; i++) assert_true(fabs(osim_function_eval(&f, x[i], NULL, NULL) - y[i]) < 1e-14);
  osim_function_eval(&f, 1e-12, NULL, &d2);
  assert_true(fabs(d2) < 1e-9);
  osim_function_eval(&f, 4.0 - 1e-12, NULL, &d2);
  assert_true(fabs(d2) < 1e-9);
  OsimFunction p = spline(&a, OSIM_FN_PIECEWISE_LINEAR, 5, x, y);
  double d1;
  assert_true(fabs(osim_function_eval(&p, 1.75, &d1, NULL) - (-0.25)) < 1e-15);
  assert_true(fabs(d1 - 1.0) < 1e-15);
  assert_true(fabs(osim_function_eval(&p, 5.0, &d1, NULL) - (-2.0)) < 1e-15);
  arena_free(&a);
}

static void test_polynomial_and_multiplier(void **state) {
  (void)state;
  double c[4] = {2, -1, 0.5, 3};
  OsimFunction p = {.kind = OSIM_FN_POLYNOMIAL, .n = 4, .coef = c};
  OsimFunction m = {.kind = OSIM_FN_MULTIPLIER, .scale = -2.0, .inner = &p};
  double d1, d2, x = 0.7;
  double v = osim_function_eval(&m, x, &d1, &d2);
  assert_true(fabs(v + 2 * (2 * x * x * x - x * x + 0.5 * x + 3)) < 1e-14);
  assert_true(fabs(d1 + 2 * (6 * x * x - 2 * x + 0.5)) < 1e-14);
  assert_true(fabs(d2 + 2 * (12 * x - 2)) < 1e-13);
}

/* ---- the oracle models ----------------------------------------------------------------- */
typedef struct {
  const char *path;
  int bodies, coords, locked, clamped, muscles, points, wraps, pathwraps, markers, couplers, actuators;
} Expect;

/* Counts from ../shared/oracle/README.md (feature table); points = PathPoint + Conditional + Moving. */
static const Expect expected[] = {
  {ORACLE "01_gait10dof18musc_walk/model/subject01.osim", 12, 10, 0, 0, 18, 60, 0, 0, 39, 0, 0},
  {ORACLE "01_gait10dof18musc_walk/model/subject01_v40000.osim", 12, 10, 0, 0, 18, 60, 0, 0, 39, 0, 0},
  {ORACLE "01_gait10dof18musc_walk/model/subject01_metabolics.osim", 12, 10, 0, 0, 18, 60, 0, 0, 39, 0, 0},
  {ORACLE "01_gait10dof18musc_walk/model/subject01_metabolics_v40000.osim", 12, 10, 0, 0, 18, 60, 0, 0, 39, 0, 0},
  {ORACLE "03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp.osim", 12, 23, 0, 0, 92, 322, 0, 0, 39, 0, 0},
  {ORACLE "03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp_v40000.osim", 12, 23, 0, 0, 92, 322, 0, 0, 39, 0, 0},
  {ORACLE "04_rajagopal2015_run_muscle_geometry/model/subject01_RRA_Adjusted.osim", 22, 39, 8, 37, 80, 288, 40, 46, 64, 2, 17},
  {ORACLE "05_arm26_elbow_flex/model/arm26.osim", 2, 2, 0, 0, 6, 32, 4, 7, 3, 0, 0},
  {ORACLE "05_arm26_elbow_flex/model/arm26_v40000.osim", 3, 2, 0, 0, 6, 32, 4, 7, 3, 0, 0},
  {ORACLE "07_double_pendulum_point_kinematics/model/double_pendulum.osim", 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 2},
  {ORACLE "models/Rajagopal2016.osim", 22, 39, 8, 37, 80, 288, 40, 46, 66, 2, 17},
  {ORACLE "models/RajagopalLaiUhlrich2023.osim", 22, 39, 8, 37, 80, 288, 44, 46, 66, 2, 17},
};

static void test_every_oracle_model_loads(void **state) {
  (void)state;
  for (size_t i = 0; i < sizeof expected / sizeof *expected; i++) {
    const Expect *e = &expected[i];
    OsimModel *m = load(oracle_file(e->path));
    int locked = 0, clamped = 0;
    for (int c = 0; c < m->ncoords; c++) locked += m->coords[c].locked, clamped += m->coords[c].clamped;
    int got[11] = {m->nbodies - 1, m->ncoords, locked, clamped, m->nmuscles, m->npoints, m->nwraps,
                   m->npathwraps, m->nmarkers, m->ncouplers, m->nactuators};
    int want[11] = {e->bodies, e->coords, e->locked, e->clamped, e->muscles, e->points, e->wraps,
                    e->pathwraps, e->markers, e->couplers, e->actuators};
    for (int k = 0; k < 11; k++)
      if (got[k] != want[k]) fail_msg("%s: count %d is %d, expected %d", e->path, k, got[k], want[k]);
    osim_free(m);
  }
}

static void test_v30_and_v40_layouts_agree(void **state) {
  (void)state;
  OsimModel *a = load(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01.osim"));
  OsimModel *b = load(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01_v40000.osim"));
  assert_int_equal(a->njoints, b->njoints);
  for (int j = 0; j < a->njoints; j++) {
    const OsimJoint *x = &a->joints[j];
    int k = osim_find_joint(b, x->name);
    assert_true(k >= 0);
    const OsimJoint *y = &b->joints[k];
    assert_string_equal(a->bodies[x->parent].name, b->bodies[y->parent].name);
    assert_string_equal(a->bodies[x->child].name, b->bodies[y->child].name);
    for (int i = 0; i < 3; i++) {
      assert_true(fabs(x->in_parent.p[i] - y->in_parent.p[i]) < 1e-6);
      assert_true(fabs(x->in_child.p[i] - y->in_child.p[i]) < 1e-6);
    }
    for (int ax = 0; ax < 6; ax++) {
      assert_int_equal(x->axes[ax].fn != NULL, y->axes[ax].fn != NULL);
      if (x->axes[ax].coord >= 0)
        assert_string_equal(a->coords[x->axes[ax].coord].name, b->coords[y->axes[ax].coord].name);
      if (x->axes[ax].fn)
        for (double t = -1.5; t < 0.5; t += 0.1)
          assert_true(fabs(osim_function_eval(x->axes[ax].fn, t, NULL, NULL) -
                           osim_function_eval(y->axes[ax].fn, t, NULL, NULL)) < 1e-5);
    }
  }
  /* muscles: parameters and path points identical */
  for (int i = 0; i < a->nmuscles; i++) {
    const OsimMuscle *u = &a->muscles[i], *v = &b->muscles[osim_find_muscle(b, u->name)];
    assert_true(u->max_isometric_force == v->max_isometric_force);
    assert_true(fabs(u->tendon_slack_length - v->tendon_slack_length) < 1e-9);
    assert_int_equal(u->npoints, v->npoints);
    for (int p = 0; p < u->npoints; p++) {
      const OsimPathPoint *pa = &a->points[u->first_point + p], *pb = &b->points[v->first_point + p];
      assert_int_equal(pa->kind, pb->kind);
      assert_string_equal(a->bodies[pa->body].name, b->bodies[pb->body].name);
      if (pa->kind != OSIM_POINT_MOVING)
        for (int k = 0; k < 3; k++) assert_true(fabs(pa->location[k] - pb->location[k]) < 1e-9);
    }
  }
  osim_free(a);
  osim_free(b);
}

/* The 2.x file's NaturalCubicSpline knee functions, read as SimmSpline (what OpenSim 4 does),
 * equal the SimmSplines of OpenSim's own 4.0 re-save of the same model (knots rounded 5e-6). */
static void test_v20302_natural_splines_as_opensim4(void **state) {
  (void)state;
  OsimModel *a = load(oracle_file(ORACLE "03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp.osim"));
  OsimModel *b = load(oracle_file(ORACLE "03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp_v40000.osim"));
  int nspl = 0;
  for (int j = 0; j < a->njoints; j++) {
    const OsimJoint *x = &a->joints[j], *y = &b->joints[osim_find_joint(b, x->name)];
    for (int ax = 0; ax < 6; ax++) {
      const OsimFunction *f = x->axes[ax].fn, *g = y->axes[ax].fn;
      if (!f) continue;
      const OsimFunction *fi = f->kind == OSIM_FN_MULTIPLIER ? f->inner : f;
      if (fi->kind != OSIM_FN_SIMM_SPLINE) continue;
      nspl++;
      for (double t = -2.1; t < 0.2; t += 0.01)
        assert_true(fabs(osim_function_eval(f, t, NULL, NULL) - osim_function_eval(g, t, NULL, NULL)) < 2e-5);
    }
  }
  assert_int_equal(nspl, 4); /* knee translations x, y on both sides */
  osim_free(a);
  osim_free(b);
}

static void test_model_details(void **state) {
  (void)state;
  OsimModel *m = load(oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26.osim"));
  const OsimMuscle *t = &m->muscles[osim_find_muscle(m, "TRIlong")];
  assert_int_equal(t->cls, OSIM_MUSCLE_THELEN2003);
  assert_true(t->max_isometric_force == 798.52 && t->optimal_fiber_length == 0.134);
  double k;
  assert_true(osim_prop(t, "KshapeActive", &k) && k == 0.5);
  assert_int_equal(t->nwraps, 3);
  assert_string_equal(m->wraps[m->pathwraps[t->first_wrap].wrap].name, "TRI");
  const OsimWrapObject *w = &m->wraps[osim_find_wrap(m, "TRIlonghh")];
  assert_int_equal(w->kind, OSIM_WRAP_ELLIPSOID);
  assert_true(w->quadrant_axis == 2 && w->quadrant_sign == 1);
  assert_true(m->gravity[1] == -9.8066); /* as written in this 2.x file */
  osim_free(m);

  m = load(oracle_file(ORACLE "01_gait10dof18musc_walk/model/subject01_v40000.osim"));
  int cp = 0, mp = 0;
  for (int i = 0; i < m->npoints; i++) {
    cp += m->points[i].kind == OSIM_POINT_CONDITIONAL;
    mp += m->points[i].kind == OSIM_POINT_MOVING;
  }
  assert_int_equal(cp, 8);
  assert_int_equal(mp, 4);
  const OsimMuscle *rf = &m->muscles[osim_find_muscle(m, "rect_fem_r")];
  const OsimPathPoint *pp = &m->points[rf->first_point + 2];
  assert_int_equal(pp->kind, OSIM_POINT_MOVING);
  assert_string_equal(m->coords[pp->moving_coord[0]].name, "knee_angle_r");
  /* x_location = 0.988523 * spline; at knot 0 (q = 0) the spline value is 0.0617576 */
  assert_true(fabs(osim_function_eval(pp->moving_fn[0], 0.0, NULL, NULL) - 0.988523 * 0.0617576) < 1e-9);
  assert_true(fabs(osim_total_mass(m) - 72.6) < 1e-6); /* the scaled subject: 72.6 kg */
  osim_free(m);

  m = load(oracle_file(ORACLE "models/Rajagopal2016.osim"));
  const OsimCoupler *c = &m->couplers[0];
  assert_string_equal(m->coords[c->dependent].name, "knee_angle_r_beta");
  assert_string_equal(m->coords[c->independent].name, "knee_angle_r");
  const OsimMuscle *mu = &m->muscles[0];
  assert_int_equal(mu->cls, OSIM_MUSCLE_MILLARD2012_EQUILIBRIUM);
  assert_true(osim_prop(mu, "ActiveForceLengthCurve/min_norm_active_fiber_length", &k));
  int ju = osim_find_joint(m, "radius_hand_r");
  assert_int_equal(m->joints[ju].kind, OSIM_JOINT_UNIVERSAL);
  assert_int_equal(m->joints[ju].ncoords, 2);
  assert_int_equal(m->coords[osim_find_coord(m, "pelvis_tx")].motion, OSIM_MOTION_TRANSLATIONAL);
  assert_int_equal(m->coords[osim_find_coord(m, "pelvis_tilt")].motion, OSIM_MOTION_ROTATIONAL);
  /* knee_angle_r_beta drives the patella's rotation and translations: coupled, as in OpenSim 4
   * (which therefore leaves it in radians in files that say inDegrees=yes, see case 04) */
  assert_int_equal(m->coords[osim_find_coord(m, "knee_angle_r_beta")].motion, OSIM_MOTION_COUPLED);
  assert_int_equal(m->coords[osim_find_coord(m, "hip_adduction_l")].motion, OSIM_MOTION_ROTATIONAL); /* slope -1 */
  assert_int_equal(m->coords[osim_find_coord(m, "knee_angle_r")].motion, OSIM_MOTION_ROTATIONAL);
  osim_free(m);
}

/* Frames declared in a body's <components> (as models built through the API have them), used
 * by a joint and by a marker; the offsets compose into body coordinates. */
static void test_component_frames(void **state) {
  (void)state;
  const char *x =
      "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects>"
      "<Body name=\"b\"><mass>1</mass><components><PhysicalOffsetFrame name=\"b_site\"><socket_parent>..</socket_parent>"
      "<translation>0.1 0.2 0.3</translation><orientation>0.3 0 0</orientation></PhysicalOffsetFrame></components></Body>"
      "</objects></BodySet><JointSet><objects><PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
      "<socket_child_frame>/bodyset/b/b_site</socket_child_frame><coordinates><Coordinate name=\"q\"/></coordinates>"
      "</PinJoint></objects></JointSet><MarkerSet><objects><Marker name=\"mk\"><socket_parent_frame>/bodyset/b/b_site"
      "</socket_parent_frame><location>0 0.1 0</location></Marker></objects></MarkerSet></Model></OpenSimDocument>";
  OsimModel *m = NULL;
  HlError err;
  assert_int_equal(osim_read_memory(x, strlen(x), "c.osim", &m, &err), HL_OK);
  const OsimJoint *j = &m->joints[0];
  assert_int_equal(j->child, 1);
  assert_true(fabs(j->in_child.p[1] - 0.2) < 1e-15 && fabs(j->in_child.r[0] - 0.3) < 1e-15);
  const OsimMarker *mk = &m->markers[0];
  assert_int_equal(mk->body, 1);
  assert_true(fabs(mk->location[0] - 0.1) < 1e-15);
  assert_true(fabs(mk->location[1] - (0.2 + 0.1 * cos(0.3))) < 1e-15);
  assert_true(fabs(mk->location[2] - (0.3 + 0.1 * sin(0.3))) < 1e-15);
  osim_free(m);
}

/* Which coordinates a degrees file holds in degrees follows the motion types: case 04's
 * Kinematics_q (inDegrees=yes) converted by them equals the radian states at the same times,
 * for all 39 coordinates (coupled knee_angle_*_beta stay in radians, translations in m). */
static void test_motion_types_decide_degrees(void **state) {
  (void)state;
  const char *dir = oracle_file(ORACLE "04_rajagopal2015_run_muscle_geometry/");
  char path[512];
  snprintf(path, sizeof path, "%smodel/subject01_RRA_Adjusted.osim", dir);
  OsimModel *m = load(path);
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  DataTable *kq = NULL, *st = NULL;
  HlError de;
  snprintf(path, sizeof path, "%sinput/cmc_Kinematics_q.sto", dir);
  if (data_table_read(path, &ro, &kq, &de)) fail_msg("%s", de.msg);
  snprintf(path, sizeof path, "%sinput/cmc_states.sto", dir);
  if (data_table_read(path, &ro, &st, &de)) fail_msg("%s", de.msg);
  assert_int_equal(kq->in_degrees, 1);
  double emax = 0;
  for (size_t r = 0; r < kq->nrows; r++) {
    size_t sr = 0;
    for (size_t i = 0; i < st->nrows; i++)
      if (fabs(st->time[i] - kq->time[r]) < fabs(st->time[sr] - kq->time[r])) sr = i;
    assert_true(fabs(st->time[sr] - kq->time[r]) < 1e-7);
    for (int c = 0; c < m->ncoords; c++) {
      char nm[256];
      snprintf(nm, sizeof nm, "%s/%s/value", m->joints[m->coords[c].joint].name, m->coords[c].name);
      long a = data_table_find(kq, m->coords[c].name), b = data_table_find(st, nm);
      assert_true(a >= 0 && b >= 0);
      double v = data_table_col(kq, (size_t)a)[r] * (m->coords[c].motion == OSIM_MOTION_ROTATIONAL ? M_PI / 180 : 1);
      emax = fmax(emax, fabs(v - data_table_col(st, (size_t)b)[sr]));
    }
  }
  assert_true(emax < 1e-7); /* 8 printed decimals of degrees */
  data_table_free(kq);
  data_table_free(st);
  osim_free(m);
}

/* ---- bad input ------------------------------------------------------------------------- */
static const char *minimal_head =
    "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\">\n<Model name=\"m\">\n"
    "<Ground name=\"ground\"/>\n<BodySet><objects>\n"
    "<Body name=\"b\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>\n"
    "</objects></BodySet>\n<JointSet><objects>\n";

static char *doc(const char *joint, const char *rest) {
  static char buf[8192];
  snprintf(buf, sizeof buf, "%s%s</objects></JointSet>\n%s</Model>\n</OpenSimDocument>\n", minimal_head, joint, rest);
  return buf;
}

static const char *pin =
    "<PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
    "<socket_child_frame>/bodyset/b</socket_child_frame>"
    "<coordinates><Coordinate name=\"q\"><range>-1 1</range></Coordinate></coordinates></PinJoint>\n";

static void test_minimal_model_and_pin(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError err;
  const char *x = doc(pin, "");
  assert_int_equal(osim_read_memory(x, strlen(x), "t.osim", &m, &err), HL_OK);
  assert_int_equal(m->njoints, 1);
  assert_int_equal(m->joints[0].axes[0].coord, 0);
  assert_true(m->joints[0].axes[0].axis[2] == 1.0);
  osim_free(m);
}

static void test_unknown_joint_is_an_error_with_line(void **state) {
  (void)state;
  HlError err;
  const char *x = doc("<EllipsoidJoint name=\"ell\"><socket_parent_frame>/ground</socket_parent_frame></EllipsoidJoint>\n", "");
  assert_int_equal(read_err(x, &err), HL_ERR_UNSUPPORTED);
  assert_non_null(strstr(err.msg, "t.osim:9: <EllipsoidJoint name=\"ell\">: joint type not supported"));
  x = doc("<FancyJoint name=\"f\"/>\n", "");
  assert_int_equal(read_err(x, &err), HL_ERR_UNSUPPORTED);
  assert_non_null(strstr(err.msg, "t.osim:9: <FancyJoint name=\"f\">: joint type not supported"));
}

static void test_bad_references_and_numbers(void **state) {
  (void)state;
  HlError err;
  const char *x = doc("<PinJoint name=\"j\"><socket_parent_frame>/bodyset/nobody</socket_parent_frame>"
                      "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates/></PinJoint>\n", "");
  assert_int_equal(read_err(x, &err), HL_ERR_REF);
  assert_non_null(strstr(err.msg, "unknown body or frame 'nobody'"));
  x = "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects>\n"
      "<Body name=\"b\"><mass>1 2</mass></Body></objects></BodySet></Model></OpenSimDocument>";
  assert_int_equal(read_err(x, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "t.osim:2: <mass> of <Body name=\"b\">: expected 1 number, found 2"));
  x = doc(pin, "<ForceSet><objects><Thelen2003Muscle name=\"mu\"><GeometryPath><PathPointSet><objects>"
               "<PathPoint name=\"p1\"><socket_parent_frame>/bodyset/b</socket_parent_frame></PathPoint>"
               "<PathPoint name=\"p2\"><socket_parent_frame>/bodyset/b</socket_parent_frame></PathPoint>"
               "</objects></PathPointSet><PathWrapSet><objects><PathWrap><wrap_object>cyl</wrap_object></PathWrap>"
               "</objects></PathWrapSet></GeometryPath></Thelen2003Muscle></objects></ForceSet>\n");
  assert_int_equal(read_err(x, &err), HL_ERR_REF);
  assert_non_null(strstr(err.msg, "unknown wrap object 'cyl'"));
  /* a pin joint with two coordinates */
  x = doc("<PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
          "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"a\"/>"
          "<Coordinate name=\"c\"/></coordinates></PinJoint>\n", "");
  assert_int_equal(read_err(x, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "a PinJoint has 1 coordinate, found 2"));
  /* spline knots not increasing */
  x = doc("<CustomJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
          "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"a\"/></coordinates>"
          "<SpatialTransform><TransformAxis name=\"rotation1\"><coordinates>a</coordinates><axis>0 0 1</axis>"
          "<SimmSpline><x>0 1 1</x><y>0 1 2</y></SimmSpline></TransformAxis></SpatialTransform></CustomJoint>\n", "");
  assert_int_equal(read_err(x, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "knots must increase strictly"));
}

static void test_unknown_force_is_a_warning(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError err;
  const char *x = doc(pin, "<ForceSet><objects><CoordinateLimitForce name=\"lim\"/></objects></ForceSet>\n");
  assert_int_equal(osim_read_memory(x, strlen(x), "t.osim", &m, &err), HL_OK);
  assert_int_equal(m->nwarnings, 1);
  assert_non_null(strstr(m->warnings[0], "t.osim:11: warning: <CoordinateLimitForce name=\"lim\">: force type not used"));
  osim_free(m);
}

/* Every prefix of a real model is rejected cleanly (never a crash, always a message). */
static void test_truncated_models_never_crash(void **state) {
  (void)state;
  FILE *f = fopen(oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26_v40000.osim"), "rb");
  assert_non_null(f);
  static char buf[100000];
  size_t n = fread(buf, 1, sizeof buf, f);
  fclose(f);
  for (size_t cut = 0; cut < n; cut += 997) {
    OsimModel *m = NULL;
    HlError err;
    int st = osim_read_memory(buf, cut, "cut.osim", &m, &err);
    assert_true(st < 0);
    assert_null(m);
    assert_true(strlen(err.msg) > 0);
  }
  OsimModel *m = NULL;
  HlError err;
  assert_int_equal(osim_read_memory(buf, n, "whole.osim", &m, &err), HL_OK);
  osim_free(m);
  assert_int_equal(read_err("<a><b></a>", &err), HL_ERR_SYNTAX);
  assert_non_null(strstr(err.msg, "t.osim:1: malformed XML"));
  assert_int_equal(osim_read_file("/nonexistent/x.osim", &m, &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "/nonexistent/x.osim: cannot open"));
}

static void test_allocation_failures_are_clean(void **state) {
  (void)state;
  FILE *f = fopen(oracle_file(ORACLE "07_double_pendulum_point_kinematics/model/double_pendulum.osim"), "rb");
  assert_non_null(f);
  static char buf[20000];
  size_t n = fread(buf, 1, sizeof buf, f);
  fclose(f);
  int ok = 0;
  for (long k = 1; k < 400 && !ok; k++) {
    OsimModel *m = NULL;
    HlError err;
    hl_alloc_fail_at(k);
    int st = osim_read_memory(buf, n, "p.osim", &m, &err);
    hl_alloc_fail_at(0);
    if (st == HL_OK) ok = 1;
    else assert_int_equal(st, HL_ERR_NOMEM);
    osim_free(m);
  }
  assert_true(ok);
}

/* ---- external loads -------------------------------------------------------------------- */
static void test_external_loads(void **state) {
  (void)state;
  OsimExternalLoads *l = NULL;
  HlError err;
  assert_int_equal(osim_loads_read_file(oracle_file(ORACLE "01_gait10dof18musc_walk/input/subject01_walk_grf.xml"), &l, &err), HL_OK);
  assert_int_equal(l->nforces, 2);
  assert_string_equal(l->forces[1].body, "calcn_l");
  assert_string_equal(l->forces[1].force_id, "1_ground_force_v");
  assert_string_equal(l->forces[1].point_id, "1_ground_force_p");
  assert_string_equal(l->forces[1].torque_id, "1_ground_torque_");
  assert_string_equal(l->datafile_path, oracle_file(ORACLE "01_gait10dof18musc_walk/input/subject01_walk_grf.mot"));
  osim_loads_free(l);
  assert_int_equal(osim_loads_read_file(oracle_file(ORACLE "03_joint_reaction_gait2392/input/foot_floor_loads.xml"), &l, &err), HL_OK);
  assert_int_equal(l->nforces, 2);
  assert_string_equal(l->forces[0].body, "calcn_r");
  assert_string_equal(l->forces[0].torque_id, "left_foot_torque_"); /* the quirk the reference keeps */
  osim_loads_free(l);
  const char *bad = "<OpenSimDocument><ExternalLoads><objects><ExternalForce name=\"x\"/></objects></ExternalLoads></OpenSimDocument>";
  assert_int_equal(osim_loads_read_memory(bad, strlen(bad), "l.xml", &l, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "l.xml:1: <ExternalForce name=\"x\">: missing <applied_to_body>"));
}


/* ---- the tree from the joint graph ------------------------------------------------------ */
static const char *tree_head =
    "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\">\n<Model name=\"m\">\n"
    "<Ground name=\"ground\"/>\n<BodySet><objects>\n"
    "<Body name=\"a\"><mass>1</mass></Body>\n"
    "<Body name=\"b\"><mass>1</mass></Body>\n"
    "<Body name=\"c\"><mass>1</mass></Body>\n"
    "</objects></BodySet>\n<JointSet><objects>\n"; /* bodies on lines 6-8, joints from line 11 */

static char *tree_doc(const char *joints, const char *rest) {
  static char buf[8192];
  snprintf(buf, sizeof buf, "%s%s</objects></JointSet>\n%s</Model>\n</OpenSimDocument>\n", tree_head, joints, rest);
  return buf;
}

#define PINJ(name, p, c) "<PinJoint name=\"" name "\"><socket_parent_frame>" p "</socket_parent_frame>" \
  "<socket_child_frame>" c "</socket_child_frame><coordinates><Coordinate name=\"q_" name "\"/></coordinates></PinJoint>\n"

/* Joints written either way round make one tree from ground (reversed where the child is reached
 * first, ground as a child included); a loop, a body left out and a joint on one body are
 * errors naming the element and its line. */
static void test_tree_from_joint_graph(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError err;
  const char *x = tree_doc(PINJ("j1", "/bodyset/a", "/ground") PINJ("j2", "/bodyset/b", "/bodyset/a")
                           PINJ("j3", "/bodyset/b", "/bodyset/c"), "");
  assert_int_equal(osim_read_memory(x, strlen(x), "t.osim", &m, &err), HL_OK);
  assert_true(m->joints[0].reversed && m->joints[1].reversed && !m->joints[2].reversed);
  assert_int_equal(m->bodies[1].parent, 0);
  assert_int_equal(m->bodies[2].parent, 1);
  assert_int_equal(m->bodies[3].parent, 2);
  assert_int_equal(m->bodies[3].joint, 2);
  assert_int_equal(m->bodies[0].joint, -1);
  osim_free(m);

  x = tree_doc(PINJ("j1", "/ground", "/bodyset/a") PINJ("j2", "/bodyset/a", "/bodyset/b")
               PINJ("j3", "/bodyset/b", "/bodyset/c") PINJ("j4", "/bodyset/c", "/ground"), "");
  assert_int_equal(read_err(x, &err), HL_ERR_UNSUPPORTED); /* breadth first: j4 reaches c from ground */
  assert_non_null(strstr(err.msg, "t.osim:13: <PinJoint name=\"j3\">: the joint closes a kinematic loop: its "
                                  "parent 'b' (reached through joint 'j2', line 12) and its child 'c' "
                                  "(reached through joint 'j4', line 14) are both already connected to ground; "
                                  "loops are not supported"));
  x = tree_doc(PINJ("j1", "/ground", "/bodyset/a") PINJ("j2", "/bodyset/a", "/ground")
               PINJ("j3", "/bodyset/a", "/bodyset/b") PINJ("j4", "/bodyset/b", "/bodyset/c"), "");
  assert_int_equal(read_err(x, &err), HL_ERR_UNSUPPORTED);
  assert_non_null(strstr(err.msg, "t.osim:12: <PinJoint name=\"j2\">: the joint closes a kinematic loop: its "
                                  "parent 'a' (reached through joint 'j1', line 11) and its child 'ground' (ground)"));
  x = tree_doc(PINJ("j1", "/ground", "/bodyset/a") PINJ("j2", "/bodyset/a", "/bodyset/b")
               PINJ("j3", "/bodyset/a", "/bodyset/b") PINJ("j4", "/bodyset/b", "/bodyset/c"), "");
  assert_int_equal(read_err(x, &err), HL_ERR_UNSUPPORTED);
  assert_non_null(strstr(err.msg, "t.osim:13: <PinJoint name=\"j3\">: the joint closes a kinematic loop: its "
                                  "parent 'a' (reached through joint 'j1', line 11) and its child 'b' "
                                  "(reached through joint 'j2', line 12)"));
  x = tree_doc(PINJ("j1", "/ground", "/bodyset/a") PINJ("j2", "/bodyset/a", "/bodyset/b"), "");
  assert_int_equal(read_err(x, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "t.osim:8: <Body name=\"c\">: the body is not connected to ground: no joint "
                                  "names it as parent or child"));
  x = tree_doc(PINJ("j1", "/ground", "/bodyset/a") PINJ("j2", "/bodyset/c", "/bodyset/b"), "");
  assert_int_equal(read_err(x, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "t.osim:7: <Body name=\"b\">: the body is not connected to ground: its joint "
                                  "'j2' (line 12) leads only to bodies that no chain of joints connects to ground"));
  x = tree_doc(PINJ("j1", "/ground", "/bodyset/a") PINJ("j2", "/bodyset/a", "/bodyset/a"), "");
  assert_int_equal(read_err(x, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "t.osim:12: <PinJoint name=\"j2\">: the joint connects body 'a' to itself"));
}

/* Enforced constraints other than couplers are refused by name and line (they would change the
 * motion); disabled ones are ignored with a warning, as OpenSim ignores them. */
static void test_constraints_refused_by_name(void **state) {
  (void)state;
  static const char *kinds[] = {"ConstantDistanceConstraint", "WeldConstraint", "PointOnLineConstraint",
                                "PointConstraint", "CoordinateCouplerConstraintX"};
  HlError err;
  for (size_t k = 0; k < sizeof kinds / sizeof *kinds; k++) {
    char rest[512], want[512];
    snprintf(rest, sizeof rest, "<ConstraintSet><objects>\n<%s name=\"lig\"><isEnforced>true</isEnforced></%s>\n"
             "</objects></ConstraintSet>\n", kinds[k], kinds[k]);
    const char *x = doc(pin, rest);
    assert_int_equal(read_err(x, &err), HL_ERR_UNSUPPORTED);
    snprintf(want, sizeof want, "t.osim:12: <%s name=\"lig\">: %s is not supported yet: hypoload takes only "
             "CoordinateCouplerConstraint", kinds[k], kinds[k]);
    if (!strstr(err.msg, want)) fail_msg("%s", err.msg);
    snprintf(rest, sizeof rest, "<ConstraintSet><objects>\n<%s name=\"lig\"><isEnforced>false</isEnforced></%s>\n"
             "</objects></ConstraintSet>\n", kinds[k], kinds[k]);
    x = doc(pin, rest);
    OsimModel *m = NULL;
    assert_int_equal(osim_read_memory(x, strlen(x), "t.osim", &m, &err), HL_OK);
    assert_int_equal(m->nwarnings, 1);
    assert_non_null(strstr(m->warnings[0], "t.osim:12: warning: "));
    assert_non_null(strstr(m->warnings[0], "disabled constraint ignored"));
    osim_free(m);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_simm_spline_reproduces_cubic),
    cmocka_unit_test(test_simm_spline_knee_smoothness),
    cmocka_unit_test(test_natural_spline_and_piecewise_linear),
    cmocka_unit_test(test_polynomial_and_multiplier),
    cmocka_unit_test(test_every_oracle_model_loads),
    cmocka_unit_test(test_v30_and_v40_layouts_agree),
    cmocka_unit_test(test_v20302_natural_splines_as_opensim4),
    cmocka_unit_test(test_model_details),
    cmocka_unit_test(test_motion_types_decide_degrees),
    cmocka_unit_test(test_component_frames),
    cmocka_unit_test(test_minimal_model_and_pin),
    cmocka_unit_test(test_unknown_joint_is_an_error_with_line),
    cmocka_unit_test(test_bad_references_and_numbers),
    cmocka_unit_test(test_unknown_force_is_a_warning),
    cmocka_unit_test(test_truncated_models_never_crash),
    cmocka_unit_test(test_allocation_failures_are_clean),
    cmocka_unit_test(test_external_loads),
    cmocka_unit_test(test_tree_from_joint_graph),
    cmocka_unit_test(test_constraints_refused_by_name),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
