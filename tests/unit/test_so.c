/* test_so.c: static optimisation — the per-frame QP against closed-form solutions (no bound
 * active, one control saturated, a lower bound, unreachable constraints, bad input), the muscle
 * force per unit activation, and joint reactions of oracle case 03 with OpenSim's own SO forces
 * applied along the muscle paths of path.h (conditional and moving points as OpenSim), and
 * so_trial_solve over oracle case 05's motion. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/error.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"
#include "hypoload/so.h"

#define ORACLE ""

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

/* One joint, three muscles with moment arms r_i and forces F_i: a_i = c_i b / sum c_j^2 with
 * c_i = r_i F_i (least norm); then the strongest saturates at 1 and the rest share the rest. */
static void test_so_qp_closed_form(void **state) {
  (void)state;
  double A[3] = {0.05 * 1000, 0.03 * 800, -0.02 * 500}, lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  SoQp p = {3, 1, A, lo, hi};
  double *w = hl_malloc(sizeof(double) * so_qp_work(3, 1)), x[3], lam[1] = {0}, res;
  int it;
  double b = 20;
  assert_int_equal(so_qp_solve(&p, &b, lam, x, &res, &it, w), SO_QP_OK);
  double c2 = A[0] * A[0] + A[1] * A[1];
  NEAR(x[0], A[0] * b / c2, 1e-12);
  NEAR(x[1], A[1] * b / c2, 1e-12);
  NEAR(x[2], 0.0, 0); /* the antagonist stays off */
  NEAR(res, 0.0, 1e-10);
  /* b large enough that muscle 0 saturates: a_0 = 1, a_1 = (b - A_0) / A_1 when <= 1 */
  b = 70;
  assert_int_equal(so_qp_solve(&p, &b, lam, x, &res, &it, w), SO_QP_OK);
  /* unconstrained shares would be a_0 = 50*70/3076 = 1.138 > 1 */
  NEAR(x[0], 1.0, 0);
  NEAR(x[1], (b - A[0]) / A[1], 1e-12);
  /* unreachable: more than all agonists together */
  b = 100;
  assert_int_equal(so_qp_solve(&p, &b, lam, x, &res, &it, w), SO_QP_NOT_MET);
  NEAR(x[0], 1.0, 0);
  NEAR(x[1], 1.0, 0);
  NEAR(res, 100 - A[0] - A[1], 1e-9);
  /* a lower bound (OpenSim's min_control 0.01): the antagonist sits on it and the agonists
   * make up for its moment: a_i = c_i (b - A_2 0.01) / sum c_j^2 */
  lo[0] = lo[1] = lo[2] = 0.01;
  b = 20;
  lam[0] = 0;
  assert_int_equal(so_qp_solve(&p, &b, lam, x, &res, &it, w), SO_QP_OK);
  NEAR(x[2], 0.01, 0);
  NEAR(x[0], A[0] * (b - A[2] * 0.01) / c2, 1e-12);
  /* bad input */
  lo[1] = 2;
  assert_int_equal(so_qp_solve(&p, &b, lam, x, &res, &it, w), SO_QP_BAD);
  lo[1] = 0.01;
  A[2] = NAN;
  assert_int_equal(so_qp_solve(&p, &b, lam, x, &res, &it, w), SO_QP_BAD);
  hl_free(w);
}

/* Two joints, five controls (one biarticular, one unbounded reserve): the KKT conditions of the
 * exact solution, x = clamp(A'lambda / 2), and A x = b. */
static void test_so_qp_two_joints_kkt(void **state) {
  (void)state;
  double A[2 * 5] = {30, 0, -20, 25, 1, 0, 40, -35, 20, 0};
  double lo[5] = {0, 0, 0, 0, -INFINITY}, hi[5] = {1, 1, 1, 1, INFINITY};
  SoQp p = {5, 2, A, lo, hi};
  double *w = hl_malloc(sizeof(double) * so_qp_work(5, 2)), x[5], lam[2] = {0, 0}, res;
  double bs[3][2] = {{10, 15}, {60, 50}, {-30, 55}};
  for (int k = 0; k < 3; k++) {
    assert_int_equal(so_qp_solve(&p, bs[k], lam, x, &res, NULL, w), SO_QP_OK);
    for (int r = 0; r < 2; r++) {
      double s = 0;
      for (int i = 0; i < 5; i++) s += A[r * 5 + i] * x[i];
      NEAR(s, bs[k][r], 1e-9);
    }
    for (int i = 0; i < 5; i++) {
      double v = 0.5 * (A[i] * lam[0] + A[5 + i] * lam[1]);
      NEAR(x[i], v < lo[i] ? lo[i] : v > hi[i] ? hi[i] : v, 1e-12);
    }
  }
  hl_free(w);
}

static void test_so_muscle_unit_force(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe;
  if (osim_read_file(oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26.osim"), &m, &oe)) fail_msg("%s", oe.msg);
  int k = osim_find_muscle(m, "BRA");
  const OsimMuscle *mu = &m->muscles[k];
  HlError err;
  double f;
  assert_int_equal(so_muscle_unit_force(m, k, SO_NONPHYSIOLOGICAL, NULL, 0.1, 0, &f, &err), 0);
  NEAR(f, mu->max_isometric_force, 0);
  /* at optimal fibre length, isometric: F0 cos(alpha0) (f_L = f_V = 1) */
  double lo = mu->optimal_fiber_length, al = mu->pennation_angle_at_optimal;
  double lmt = mu->tendon_slack_length + lo * cos(al);
  assert_int_equal(so_muscle_unit_force(m, k, SO_THELEN, NULL, lmt, 0, &f, &err), 0);
  NEAR(f, mu->max_isometric_force * cos(al), 1e-9);
  SoCurves *c = so_curves_new(&err);
  assert_non_null(c);
  assert_int_equal(so_muscle_unit_force(m, k, SO_DEGROOTE, c, lmt, 0, &f, &err), 0);
  NEAR(f, mu->max_isometric_force * cos(al), 2e-3 * mu->max_isometric_force); /* De Groote f_L(1) ~ 1 */
  /* shortening lowers, lengthening raises the force; Thelen's concentric branch in closed
   * form (Af from the muscle, 0.3 here): f_V = (1 + v) / (1 - v / Af), v = -0.1 per v_max */
  double vmax = mu->max_contraction_velocity * lo, vm = -0.1 * vmax;
  double lm = sqrt(pow(lmt - mu->tendon_slack_length, 2) + pow(lo * sin(al), 2)), ca = (lmt - mu->tendon_slack_length) / lm;
  assert_int_equal(so_muscle_unit_force(m, k, SO_THELEN, NULL, lmt, vm / ca, &f, &err), 0);
  NEAR(f, mu->max_isometric_force * cos(al) * (0.9 / (1 + 0.1 / 0.3)), 1e-9);
  double fe;
  assert_int_equal(so_muscle_unit_force(m, k, SO_DEGROOTE, c, lmt, 0.05 * vmax, &fe, &err), 0);
  assert_true(fe > mu->max_isometric_force * cos(al) * 1.01);
  /* a slack tendon longer than the path: no force */
  assert_int_equal(so_muscle_unit_force(m, k, SO_THELEN, NULL, 0.5 * mu->tendon_slack_length, 0, &f, &err), 1);
  NEAR(f, 0.0, 0);
  /* bad parameters name the muscle */
  m->muscles[k].optimal_fiber_length = -1;
  assert_int_equal(so_muscle_unit_force(m, k, SO_THELEN, NULL, lmt, 0, &f, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "muscle 'BRA'"));
  assert_non_null(strstr(err.msg, "arm26.osim:"));
  m->muscles[k].max_isometric_force = 0;
  assert_int_equal(so_muscle_unit_force(m, k, SO_NONPHYSIOLOGICAL, NULL, lmt, 0, &f, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "max_isometric_force"));
  so_curves_free(c);
  osim_free(m);
}

/* path_eval_forces: over single cylinders (case 04, geodesic) and straight paths the generalized
 * force of a unit tension is the moment arm -dl/dq; over arm26's humeral-head ellipsoid it is not
 * (OpenSim's planar path is not a geodesic), nor quite over two cylinders in series. */
static void test_so_path_forces_against_moment_arms(void **state) {
  (void)state;
  const char *files[2] = {oracle_file(ORACLE "04_rajagopal2015_run_muscle_geometry/model/subject01_RRA_Adjusted.osim"),
                          oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26.osim")};
  for (int f = 0; f < 2; f++) {
    OsimModel *m = NULL;
    HlError oe;
    HlError he = {0};
    if (osim_read_file(files[f], &m, &oe)) fail_msg("%s", oe.msg);
    PathSet *ps = NULL;
    PathModelFk *fk = NULL;
    assert_int_equal(path_set_new(m, 0, &ps, NULL, &he), 0);
    assert_int_equal(path_model_fk_new(m, &fk, &he), 0);
    double *q = hl_calloc((size_t)m->ncoords, sizeof(double));
    int coords[3], nc = 0;
    const char *names[2][3] = {{"hip_flexion_r", "knee_angle_r", "ankle_angle_r"}, {"r_shoulder_elev", "r_elbow_flex", NULL}};
    for (int i = 0; i < 3 && names[f][i]; i++) coords[nc++] = osim_find_coord(m, names[f][i]);
    q[coords[1]] = f == 0 ? -0.3 : 0.8; /* knee / elbow bent so the wraps engage */
    path_apply_couplers(m, q);
    double *l1 = hl_malloc(sizeof(double) * (size_t)m->nmuscles * 2), *l2 = l1 + m->nmuscles;
    double *arm = hl_malloc(sizeof(double) * (size_t)m->nmuscles * nc * 2), *gen = arm + (size_t)m->nmuscles * nc;
    double *w1 = hl_malloc(sizeof(double) * path_eval_work(ps)), *w2 = hl_malloc(sizeof(double) * path_force_work(ps));
    assert_int_equal(path_eval_all(ps, path_model_fk, fk, q, nc, coords, l1, arm, NULL, NULL, w1, &he), 0);
    assert_int_equal(path_eval_forces(ps, path_model_fk, fk, q, nc, coords, l2, gen, w2, &he), 0);
    double worst = 0, worst_ell = 0, worst_two = 0;
    for (int k = 0; k < m->nmuscles; k++) {
      NEAR(l2[k], l1[k], 0);
      int ell = 0;
      for (int j = 0; j < m->muscles[k].nwraps; j++)
        ell |= m->wraps[m->pathwraps[m->muscles[k].first_wrap + j].wrap].kind == OSIM_WRAP_ELLIPSOID;
      for (int c = 0; c < nc; c++) {
        double d = fabs(gen[(size_t)k * nc + c] - arm[(size_t)k * nc + c]);
        if (ell) worst_ell = fmax(worst_ell, d);
        else if (m->muscles[k].nwraps > 1) worst_two = fmax(worst_two, d);
        else worst = fmax(worst, d);

      }
    }
    print_message("%s: |path force - moment arm| max %.2e m over single cylinders or none, %.2e m "
                  "over two cylinders, %.2e m with an ellipsoid\n", f == 0 ? "case 04" : "case 05",
                  worst, worst_two, worst_ell);
    assert_true(worst < 2e-7); /* central differences of both, h = 1e-6 */
    /* two objects: the 0.5 mm stopping rule leaves the path not quite stationary (gasmed_r knee
     * 0.8 %) */
    assert_true(worst_two < 2e-4);
    if (f == 1) assert_true(worst_ell > 1e-5);
    hl_free(q), hl_free(l1), hl_free(arm), hl_free(w1), hl_free(w2);
    path_model_fk_free(fk);
    path_set_free(ps);
    osim_free(m);
  }
}

/* Case 03: OpenSim's JointReaction from its own SO forces. Muscle tensions go along the paths of
 * path.h (path_length vertices, path_point_forces), with the reference residual actuators and
 * the GRF; hip_r on femur_r and on pelvis, ground_pelvis on pelvis, against the reference. */
static double cv(Sx x) {
  double v = NAN;
  sx_is_const(x, &v);
  return v;
}

static void test_so_case03_joint_reactions_along_paths(void **state) {
  (void)state;
  const char *dir = oracle_file(ORACLE "03_joint_reaction_gait2392/");
  char path[512];
  HlError he = {0};
  OsimModel *m = NULL;
  HlError oe;
  snprintf(path, sizeof path, "%smodel/subject01_simbody_adjusted_StaticOp.osim", dir);
  if (osim_read_file(path, &m, &oe)) fail_msg("%s", oe.msg);
  ModelTree *t = NULL;
  HlError me;
  assert_int_equal(model_tree_new(m, &t, &me), 0);
  PathSet *ps = NULL;
  assert_int_equal(path_set_new(m, 0, &ps, NULL, &he), 0);
  PathModelFk *fk = NULL;
  assert_int_equal(path_model_fk_new(m, &fk, &he), 0);
  const int n = m->ncoords;
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  DataTable *kin = NULL, *grf = NULL, *so = NULL, *ref = NULL;
  HlError de;
  snprintf(path, sizeof path, "%sinput/subject01_walk1_Kinematics.sto", dir);
  if (data_table_read(path, &ro, &kin, &de)) fail_msg("%s", de.msg);
  const char *kn[64];
  for (int c = 0; c < n; c++) {
    long col = data_table_find(kin, m->coords[c].name);
    assert_true(col >= 0);
    kn[c] = kin->names[col];
  }
  DataPipeline pipe;
  data_pipeline_named("opensim", &pipe);
  pipe.cutoff = 0;
  DataReference *kref = NULL, *gref = NULL;
  if (data_reference_build(kin, kn, (size_t)n, DATA_ROLE_KINEMATICS, &pipe, 0, &kref, &de)) fail_msg("%s", de.msg);
  OsimExternalLoads *L = NULL;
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
  data_pipeline_named("opensim", &pipe);
  if (data_reference_build(grf, gn, 18, DATA_ROLE_FORCES, &pipe, 0, &gref, &de)) fail_msg("%s", de.msg);
  snprintf(path, sizeof path, "%sreference/subject01_StaticOptimization_force.sto", dir);
  if (data_table_read(path, &ro, &so, &de)) fail_msg("%s", de.msg);
  snprintf(path, sizeof path, "%sreference/subject01_JointReaction_ReactionLoads.sto", dir);
  if (data_table_read(path, &ro, &ref, &de)) fail_msg("%s", de.msg);
  long mcol[256];
  for (int k = 0; k < m->nmuscles; k++) {
    mcol[k] = data_table_find(so, m->muscles[k].name);
    assert_true(mcol[k] >= 0);
  }
  int pelvis = osim_find_body(m, "pelvis"), femur = osim_find_body(m, "femur_r");
  int jp = osim_find_joint(m, "ground_pelvis"), jh = osim_find_joint(m, "hip_r");
  const char *cols[3] = {"ground_pelvis_on_pelvis_in_ground_f", "hip_r_on_femur_r_in_femur_r_f", "hip_r_on_pelvis_in_femur_r_f"};
  double se[3][3] = {{0}}, mx[3][3] = {{0}}, peak = 0;
  ModelLoad *loads = hl_calloc(4096, sizeof *loads);
  PathFrame *fr = hl_calloc((size_t)m->nbodies, sizeof *fr);
  int rows = 0, nconditional = 0, nmoving = 0;
  for (size_t r = 0; r < ref->nrows; r += 3) { /* every third row keeps the test short */
    double tm = ref->time[r];
    size_t sr = 0;
    while (sr < so->nrows && fabs(so->time[sr] - tm) > 1e-6) sr++;
    assert_true(sr < so->nrows);
    SxGraph *g = sx_graph_new();
    Arena a;
    arena_init(&a);
    Sx *q = arena_alloc(&a, 3 * (size_t)n * sizeof(Sx)), *qd = q + n, *qdd = q + 2 * n;
    double qv[64];
    for (int c = 0; c < n; c++) {
      double d[3], s = m->coords[c].motion == OSIM_MOTION_ROTATIONAL ? M_PI / 180 : 1.0;
      data_reference_eval(kref, (size_t)c, tm, 2, d);
      qv[c] = d[0] * s;
      q[c] = sx_num(g, qv[c]), qd[c] = sx_num(g, d[1] * s), qdd[c] = sx_num(g, d[2] * s);
    }
    ModelKin k;
    assert_int_equal(model_kin(t, g, q, qd, qdd, &a, &k, &me), 0);
    assert_int_equal(path_model_fk(fk, qv, fr), 0);
    int nl = 0;
    for (int mk = 0; mk < m->nmuscles; mk++) {
      PathVertex v[PATH_MAX_VERTICES];
      int nv;
      double len, F[3 * PATH_MAX_VERTICES];
      assert_int_equal(path_length(ps, mk, fr, qv, &len, v, &nv, &he), 0);
      if (nv < m->muscles[mk].npoints) nconditional++;
      path_point_forces(v, nv, data_table_col(so, (size_t)mcol[mk])[sr], F);
      for (int i = 0; i < nv; i++) {
        if (v[i].point >= 0 && m->points[v[i].point].kind == OSIM_POINT_MOVING) nmoving++;
        loads[nl].body = v[i].body;
        loads[nl].point = sx_v3_num(g, v[i].ground[0], v[i].ground[1], v[i].ground[2]);
        loads[nl].force = sx_v3_num(g, F[3 * i], F[3 * i + 1], F[3 * i + 2]);
        loads[nl].torque = sx_v3_num(g, 0, 0, 0);
        nl++;
      }
    }
    for (int i = 0; i < 2; i++) { /* GRF: point, force, torque in ground */
      double vv[9];
      for (int c = 0; c < 9; c++) data_reference_eval(gref, (size_t)(9 * i + c), tm, 0, &vv[c]);
      loads[nl].body = osim_find_body(m, L->forces[i].body);
      loads[nl].point = sx_v3_num(g, vv[0], vv[1], vv[2]);
      loads[nl].force = sx_v3_num(g, vv[3], vv[4], vv[5]);
      loads[nl].torque = sx_v3_num(g, vv[6], vv[7], vv[8]);
      nl++;
    }
    double Fr[3], Mr[3]; /* residual actuators: -x, -y, -z of ground, control x 1 */
    for (int ax = 0; ax < 3; ax++) {
      char nf[3] = {'F', (char)('X' + ax), 0}, nt[3] = {'M', (char)('X' + ax), 0};
      Fr[ax] = -data_table_col(so, (size_t)data_table_find(so, nf))[sr];
      Mr[ax] = -data_table_col(so, (size_t)data_table_find(so, nt))[sr];
    }
    loads[nl].body = pelvis;
    loads[nl].point = model_station_pos(&k, pelvis, sx_v3_num(g, -0.0724376, 0, 0));
    loads[nl].force = sx_v3_num(g, Fr[0], Fr[1], Fr[2]);
    loads[nl].torque = sx_v3_num(g, Mr[0], Mr[1], Mr[2]);
    nl++;
    Sx tau[64];
    ModelWrench *w = arena_alloc(&a, (size_t)m->njoints * sizeof *w);
    assert_int_equal(model_id(&k, sx_v3_num(g, m->gravity[0], m->gravity[1], m->gravity[2]), nl, loads, tau, w, &me), 0);
    SxV3 f[3], mo, p;
    model_reaction(&k, w, jp, 1, 0, &f[0], &mo, &p);
    model_reaction(&k, w, jh, 1, femur, &f[1], &mo, &p);
    model_reaction(&k, w, jh, 0, femur, &f[2], &mo, &p);
    for (int j = 0; j < 3; j++) {
      double got[3] = {cv(f[j].x), cv(f[j].y), cv(f[j].z)};
      for (int ax = 0; ax < 3; ax++) {
        char nm[96];
        snprintf(nm, sizeof nm, "%s%c", cols[j], 'x' + ax);
        long c = data_table_find(ref, nm);
        assert_true(c >= 0);
        double want = data_table_col(ref, (size_t)c)[r], d = got[ax] - want;
        se[j][ax] += d * d;
        mx[j][ax] = fmax(mx[j][ax], fabs(d));
        if (j == 1) peak = fmax(peak, fabs(want));
      }
    }
    rows++;
    arena_free(&a);
    sx_graph_free(g);
  }
  print_message("case 03 joint reactions along path.h paths, %d rows (hip force peak %.1f N; "
                "%d conditional points off, %d moving-point vertices):\n", rows, peak, nconditional, nmoving);
  for (int j = 0; j < 3; j++)
    for (int ax = 0; ax < 3; ax++)
      print_message("  %s%c rms %.3f N max %.3f N (%.3f %% of peak)\n", cols[j], 'x' + ax,
                    sqrt(se[j][ax] / rows), mx[j][ax], 100 * mx[j][ax] / peak);
  assert_true(nconditional > 0 && nmoving > 0); /* the paths do exercise both kinds */
  for (int j = 1; j < 3; j++)
    for (int ax = 0; ax < 3; ax++) assert_true(mx[j][ax] < 0.02 * peak); /* the goal */
  for (int ax = 0; ax < 3; ax++) assert_true(mx[0][ax] < 0.02 * peak);
  hl_free(loads), hl_free(fr);
  data_table_free(kin), data_table_free(grf), data_table_free(so), data_table_free(ref);
  data_reference_free(kref), data_reference_free(gref);
  osim_loads_free(L);
  path_model_fk_free(fk);
  path_set_free(ps);
  model_tree_free(t);
  osim_free(m);
}

/* so_trial_solve over oracle case 05 (arm26, non-physiological, every 10th frame): one row per
 * kept frame, controls within their bounds, every frame's ID forces met, F = a F_M0; a time
 * range without frames is an input error naming the coordinates file. */
static void test_so_trial_arm26_frames(void **state) {
  (void)state;
  const char *model = oracle_file(ORACLE "05_arm26_elbow_flex/model/arm26.osim");
  const char *ik = oracle_file(ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot");
  OsimModel *m = NULL;
  HlError oe;
  HlError me;
  HlError de;
  HlError e;
  ModelTree *t = NULL;
  DataTable *k = NULL;
  DataReference *ref = NULL;
  assert_int_equal(osim_read_file(model, &m, &oe), 0);
  assert_int_equal(model_tree_new(m, &t, &me), 0);
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  assert_int_equal(data_table_read(ik, &ro, &k, &de), 0);
  int n = m->ncoords, has[16], nused = 0;
  double scale[16];
  const char *names[16];
  assert_true(n <= 16);
  for (int c = 0; c < n; c++) {
    long col = data_table_find(k, m->coords[c].name);
    has[c] = col >= 0;
    scale[c] = k->in_degrees == 1 && m->coords[c].motion == OSIM_MOTION_ROTATIONAL ? M_PI / 180 : 1.0;
    if (col >= 0) names[nused++] = k->names[col];
  }
  DataPipeline pl;
  data_pipeline_named("opensim", &pl);
  pl.cutoff = 6;
  assert_int_equal(data_reference_build(k, names, (size_t)nused, DATA_ROLE_KINEMATICS, &pl, 0, &ref, &de), 0);
  SoTrial *so = so_trial_new(m, t, SO_NONPHYSIOLOGICAL, &e);
  assert_non_null(so);
  SoTrialInput in = {.kin_name = ik, .kin = ref, .kin_has = has, .kin_scale = scale, .from = -INFINITY,
                     .to = INFINITY, .step = 10};
  SoTrialResult r;
  assert_int_equal(so_trial_solve(so, &in, &r, &e), HL_OK);
  assert_int_equal(r.nact, 6);
  assert_int_equal(r.nmus, 6);
  assert_int_equal(r.nshort, 0);
  assert_int_equal((int)r.act->nrows, (int)((ref->ngrid + 9) / 10));
  for (int i = 0; i < r.nact; i++) {
    const OsimMuscle *mu = &m->muscles[r.muscle[i]];
    assert_string_equal(r.names[i], mu->name);
    for (size_t o = 0; o < r.act->nrows; o++) {
      double a = data_table_col(r.act, (size_t)i)[o];
      assert_true(a >= 0 && a <= 1);
      NEAR(data_table_col(r.frc, (size_t)i)[o], a * mu->max_isometric_force, 1e-9 * mu->max_isometric_force);
    }
  }
  so_trial_result_free(&r);
  in.from = 50, in.to = 60;
  assert_int_equal(so_trial_solve(so, &in, &r, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "arm26_InverseKinematics.mot: no frames inside the requested time range"));
  so_trial_result_free(&r);
  so_trial_free(so);
  data_reference_free(ref);
  data_table_free(k);
  model_tree_free(t);
  osim_free(m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_so_qp_closed_form),
      cmocka_unit_test(test_so_qp_two_joints_kkt),
      cmocka_unit_test(test_so_muscle_unit_force),
      cmocka_unit_test(test_so_path_forces_against_moment_arms),
      cmocka_unit_test(test_so_case03_joint_reactions_along_paths),
      cmocka_unit_test(test_so_trial_arm26_frames),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
