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

#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "oracle_table.h"

#define ORACLE "../shared/oracle/"

static OsimModel *load(const char *path) {
  OsimModel *m = NULL;
  OsimErr err;
  if (osim_read_file(path, &m, &err) != OSIM_OK) fail_msg("%s", err.msg);
  return m;
}

static OsimModel *load_mem(const char *xml) {
  OsimModel *m = NULL;
  OsimErr err;
  if (osim_read_memory(xml, strlen(xml), "mem.osim", &m, &err) != OSIM_OK) fail_msg("%s", err.msg);
  return m;
}

static ModelTree *tree(const OsimModel *m) {
  ModelTree *t = NULL;
  ModelErr err;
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
  OsimModel *m = load(ORACLE "01_gait10dof18musc_walk/model/subject01_v40000.osim");
  OsimModel *r = load(ORACLE "models/RajagopalLaiUhlrich2023.osim");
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
    SxErr se;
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

/* ---- case 07: point kinematics ----------------------------------------------------------- */
static void test_case07_point_kinematics(void **state) {
  (void)state;
  OsimModel *m = load(ORACLE "07_double_pendulum_point_kinematics/model/double_pendulum.osim");
  ModelTree *t = tree(m);
  int body = osim_find_body(m, "rod2");
  double pt[3] = {0, 0, 0};
  ModelErr err;
  SxFunc *f = model_station_func_new(t, 1, &body, pt, &err);
  if (!f) fail_msg("%s", err.msg);
  Table in, ref;
  assert_int_equal(table_read(ORACLE "07_double_pendulum_point_kinematics/input/double_pendulum_run.sto", &in), 0);
  assert_int_equal(table_read(ORACLE "07_double_pendulum_point_kinematics/reference/double_pendulum_PointKinematics_COM_pos.sto", &ref), 0);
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
  OsimModel *m = load(ORACLE "07_double_pendulum_point_kinematics/model/double_pendulum.osim");
  ModelTree *t = tree(m);
  ModelErr err;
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
  ModelErr err;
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

/* ID is linear in qdd with a symmetric positive-definite mass matrix, and for a passive chain
 * the power sum(tau qd) equals dE/dt (E = kinetic + potential energy, d/dt by central
 * differences along q(t) = q0 + qd0 t + qdd0 t^2 / 2). Gait model: splines, couplings. */
static void test_mass_matrix_and_energy_balance(void **state) {
  (void)state;
  OsimModel *m = load(ORACLE "01_gait10dof18musc_walk/model/subject01.osim");
  ModelTree *t = tree(m);
  ModelErr err;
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
  SxErr se;
  SxFunc *ef = sx_func_new("energy", 2, in, 1, &out, &se);
  if (!ef) fail_msg("%s", se.msg);
  double q0[16], v0[16], a0[16], zero[16] = {0}, tau[16], tau0[16], M[16][16];
  srand(3);
  for (int i = 0; i < n; i++) {
    q0[i] = 0.8 * rand() / RAND_MAX - 0.6;
    v0[i] = 2.0 * rand() / RAND_MAX - 1.0;
    a0[i] = 4.0 * rand() / RAND_MAX - 2.0;
  }
  double g0[3] = {0, 0, 0};
  id_eval(f, q0, zero, zero, g0, NULL, tau0, NULL);
  for (int j = 0; j < n; j++) {
    double e[16] = {0};
    e[j] = 1;
    id_eval(f, q0, zero, e, g0, NULL, tau, NULL);
    for (int i = 0; i < n; i++) M[i][j] = tau[i] - tau0[i];
  }
  for (int i = 0; i < n; i++) {
    assert_true(M[i][i] > 0);
    for (int j = 0; j < n; j++) assert_true(fabs(M[i][j] - M[j][i]) < 1e-10 * (1 + fabs(M[i][j])));
  }
  double h = 1e-5, Ep, Em, qp[16], qm[16], vp[16], vm[16];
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
  print_message("energy balance: sum tau qd = %.9f W, dE/dt = %.9f W\n", power, dE);
  assert_true(fabs(power - dE) < 1e-5 * (1 + fabs(power)));
  sx_func_free(ef);
  sx_func_free(f);
  sx_graph_free(gr);
  arena_free(&a);
  model_tree_free(t);
  osim_free(m);
}

/* Station Jacobian times qd equals the station velocity (Rajagopal: universal joints, splines). */
static void test_station_jacobian(void **state) {
  (void)state;
  OsimModel *m = load(ORACLE "models/Rajagopal2016.osim");
  ModelTree *t = tree(m);
  ModelErr err;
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
  SxErr se;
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
  OsimModel *m = load(ORACLE "models/Rajagopal2016.osim");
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
                            double fc, double t0, double t1, Err2 *e, int *ncoords) {
  OsimModel *m = load(model);
  ModelTree *t = tree(m);
  ModelErr err;
  OsimExternalLoads *L = NULL;
  OsimErr oe;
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
    double s = (ik.in_degrees && m->coords[c].motion != OSIM_MOTION_TRANSLATIONAL) ? M_PI / 180 : 1;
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
  id_vs_reference(ORACLE "05_arm26_elbow_flex/model/arm26.osim", ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot",
                  NULL, ORACLE "05_arm26_elbow_flex/reference/ID/UnfilteredResults/arm26_InverseDynamics.sto", -1, 0.025, 0.975, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.01 && e[c].max < 0.05);
  print_message("case 05 unfiltered ID, whole 0-1 s:\n");
  id_vs_reference(ORACLE "05_arm26_elbow_flex/model/arm26_v40000.osim", ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot",
                  NULL, ORACLE "05_arm26_elbow_flex/reference/ID/UnfilteredResults/arm26_InverseDynamics.sto", -1, 0, 1, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.05 && e[c].max < 0.3);
}

static void test_case05_arm26_id_filtered(void **state) {
  (void)state;
  Err2 e[4];
  int n;
  print_message("case 05 filtered (6 Hz) ID, 0.05-0.95 s:\n");
  id_vs_reference(ORACLE "05_arm26_elbow_flex/model/arm26.osim", ORACLE "05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot",
                  NULL, ORACLE "05_arm26_elbow_flex/reference/ID/FilteredResults/arm26_InverseDynamics.sto", 6.0, 0.05, 0.95, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.002 && e[c].max < 0.005);
}

static void test_case01_gait_id(void **state) {
  (void)state;
  Err2 e[16];
  int n;
  print_message("case 01 ID (6 Hz filter here, two GRFs), 0.1-2.4 s:\n");
  id_vs_reference(ORACLE "01_gait10dof18musc_walk/model/subject01.osim", ORACLE "01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot",
                  ORACLE "01_gait10dof18musc_walk/input/subject01_walk_grf.xml",
                  ORACLE "01_gait10dof18musc_walk/reference/ID/subject01_walk_ID.sto", 6.0, 0.1, 2.4, e, &n);
  for (int c = 0; c < n; c++) assert_true(e[c].rms < 0.02 && e[c].max < 0.05); /* goal: RMS < 0.5 N m */
}

static void test_id_graph_build_time(void **state) {
  (void)state;
  OsimModel *m = load(ORACLE "models/Rajagopal2016.osim");
  ModelTree *t = tree(m);
  ModelErr err;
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

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_fn_on_sx_matches_double),
    cmocka_unit_test(test_case07_point_kinematics),
    cmocka_unit_test(test_double_pendulum_closed_form),
    cmocka_unit_test(test_free_body),
    cmocka_unit_test(test_mass_matrix_and_energy_balance),
    cmocka_unit_test(test_station_jacobian),
    cmocka_unit_test(test_coupler),
    cmocka_unit_test(test_case05_arm26_id_unfiltered),
    cmocka_unit_test(test_case05_arm26_id_filtered),
    cmocka_unit_test(test_case01_gait_id),
    cmocka_unit_test(test_id_graph_build_time),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
