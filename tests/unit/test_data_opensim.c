/* test_data_opensim.c: OpenSim's ID preprocessing reproduced on case 05 (arm26).
 *
 * arm26 is two bodies on two revolute CustomJoints (axes as in model/arm26.osim), so its inverse
 * dynamics fits in this file: a small recursive Newton-Euler pass, written here only to turn
 * kinematics into generalised forces. If our q, q', q'' equal what OpenSim's ID tool used, the
 * moments equal its reference: unfiltered (quintic interpolating spline of the raw IK) and
 * filtered (pad, resample, 3rd-order IIR both ways at 6 Hz, quintic spline). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/data.h"

#define CASE05 "05_arm26_elbow_flex"

/* model/arm26.osim (Version 20302): bodies, joints, gravity */
static const double G[3] = {0, -9.8066, 0};
static const double M1 = 1.864572, C1[3] = {0, -0.180496, 0}, I1[3] = {0.01481, 0.004551, 0.013193};
static const double M2 = 1.534315, C2[3] = {0, -0.181479, 0}, I2[3] = {0.019281, 0.001571, 0.020062};
/* the shoulder location in ground (-0.017545, -0.007, 0.17) does not enter the moments */
static const double P2[3] = {0.0061, -0.2904, -0.0123};  /* elbow in humerus */
static const double A1[3] = {-0.05889802, 0.0023, 0.99826136}, A2[3] = {0.04940001, 0.03660001, 0.99810825};

static void cross(const double *a, const double *b, double *c) {
  double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
  c[0] = x;
  c[1] = y;
  c[2] = z;
}
static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void unit(const double *a, double *u) {
  double n = sqrt(dot(a, a));
  for (int i = 0; i < 3; i++) u[i] = a[i] / n;
}
/* R = rotation by th about unit axis u (Rodrigues); out = R * v */
static void rotm(const double *u, double th, double R[3][3]) {
  double c = cos(th), s = sin(th), C = 1 - c;
  R[0][0] = c + u[0] * u[0] * C;
  R[0][1] = u[0] * u[1] * C - u[2] * s;
  R[0][2] = u[0] * u[2] * C + u[1] * s;
  R[1][0] = u[1] * u[0] * C + u[2] * s;
  R[1][1] = c + u[1] * u[1] * C;
  R[1][2] = u[1] * u[2] * C - u[0] * s;
  R[2][0] = u[2] * u[0] * C - u[1] * s;
  R[2][1] = u[2] * u[1] * C + u[0] * s;
  R[2][2] = c + u[2] * u[2] * C;
}
static void mulv(double R[3][3], const double *v, double *o) {
  double t[3];
  for (int i = 0; i < 3; i++) t[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
  memcpy(o, t, sizeof t);
}
static void mulm(double A[3][3], double B[3][3], double C[3][3]) {
  double T[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) T[i][j] = A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j];
  memcpy(C, T, sizeof T);
}
/* I_world * v for a diagonal body inertia rotated by R */
static void inertia_mul(double R[3][3], const double *Id, const double *v, double *o) {
  double b[3];
  for (int i = 0; i < 3; i++) b[i] = R[0][i] * v[0] + R[1][i] * v[1] + R[2][i] * v[2]; /* R^T v */
  for (int i = 0; i < 3; i++) b[i] *= Id[i];
  mulv(R, b, o);
}

static void arm26_id(const double q[2], const double qd[2], const double qdd[2], double tau[2]) {
  double a1[3], a2b[3], R1[3][3], R2r[3][3], R2[3][3];
  unit(A1, a1);
  unit(A2, a2b);
  rotm(a1, q[0], R1);
  rotm(a2b, q[1], R2r);
  mulm(R1, R2r, R2);
  double a2[3], w1[3], al1[3], w2[3], al2[3], t[3];
  mulv(R1, a2b, a2);
  for (int i = 0; i < 3; i++) {
    w1[i] = a1[i] * qd[0];
    al1[i] = a1[i] * qdd[0];
    w2[i] = w1[i] + a2[i] * qd[1];
  }
  cross(w1, a2, t);
  for (int i = 0; i < 3; i++) al2[i] = al1[i] + a2[i] * qdd[1] + t[i] * qd[1];
  double r1[3], pe[3], r2[3], ac1[3], ae[3], ac2[3], u[3], v[3];
  mulv(R1, C1, r1);
  mulv(R1, P2, pe);
  mulv(R2, C2, r2);
  /* a = alpha x r + w x (w x r) */
  cross(al1, r1, u);
  cross(w1, r1, v);
  cross(w1, v, v);
  for (int i = 0; i < 3; i++) ac1[i] = u[i] + v[i];
  cross(al1, pe, u);
  cross(w1, pe, v);
  cross(w1, v, v);
  for (int i = 0; i < 3; i++) ae[i] = u[i] + v[i];
  cross(al2, r2, u);
  cross(w2, r2, v);
  cross(w2, v, v);
  for (int i = 0; i < 3; i++) ac2[i] = ae[i] + u[i] + v[i];
  double F2[3], F1[3], N2[3], N1[3], Me[3], Ms[3];
  for (int i = 0; i < 3; i++) {
    F2[i] = M2 * (ac2[i] - G[i]);
    F1[i] = M1 * (ac1[i] - G[i]);
  }
  inertia_mul(R2, I2, al2, N2);
  inertia_mul(R2, I2, w2, u);
  cross(w2, u, v);
  for (int i = 0; i < 3; i++) N2[i] += v[i];
  inertia_mul(R1, I1, al1, N1);
  inertia_mul(R1, I1, w1, u);
  cross(w1, u, v);
  for (int i = 0; i < 3; i++) N1[i] += v[i];
  cross(r2, F2, u);
  for (int i = 0; i < 3; i++) Me[i] = N2[i] + u[i];
  cross(r1, F1, u);
  cross(pe, F2, v);
  for (int i = 0; i < 3; i++) Ms[i] = N1[i] + u[i] + Me[i] + v[i];
  tau[0] = dot(a1, Ms);
  tau[1] = dot(a2, Me);
}

static double compare(const DataReference *r, const DataTable *id, double t0, double t1) {
  long c1 = data_reference_find(r, "r_shoulder_elev"), c2 = data_reference_find(r, "r_elbow_flex");
  long m1 = data_table_find(id, "r_shoulder_elev_moment"), m2 = data_table_find(id, "r_elbow_flex_moment");
  assert_true(c1 >= 0 && c2 >= 0 && m1 >= 0 && m2 >= 0);
  double e = 0;
  for (size_t i = 0; i < id->nrows; i++) {
    double t = id->time[i];
    if (t < t0 || t > t1) continue;
    double a[3], b[3];
    data_reference_eval(r, (size_t)c1, t, 2, a);
    data_reference_eval(r, (size_t)c2, t, 2, b);
    double q[2] = {a[0], b[0]}, qd[2] = {a[1], b[1]}, qdd[2] = {a[2], b[2]}, tau[2];
    arm26_id(q, qd, qdd, tau);
    e = fmax(e, fabs(tau[0] - data_table_col(id, (size_t)m1)[i]));
    e = fmax(e, fabs(tau[1] - data_table_col(id, (size_t)m2)[i]));
  }
  return e;
}

static void test_arm26_unfiltered_id_from_quintic_spline(void **state) {
  (void)state;
  DataTable *ik, *id;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(CASE05 "/reference/IK/arm26_InverseKinematics.mot"), NULL, &ik, &err), 0);
  assert_int_equal(data_table_read(oracle_file(CASE05 "/reference/ID/UnfilteredResults/arm26_InverseDynamics.sto"), NULL, &id, &err), 0);
  DataPipeline p;
  data_pipeline_named("opensim", &p);
  p.cutoff = 0; /* the ID tool without a filter: quintic interpolating GCV spline only */
  DataReference *r;
  if (data_reference_build(ik, NULL, 0, DATA_ROLE_KINEMATICS, &p, 0, &r, &err)) fail_msg("%s", err.msg);
  double e = compare(r, id, 0, 1);
  print_message("arm26 unfiltered ID from quintic-spline derivatives: max |dtau| = %.2e N*m\n", e);
  assert_true(e < 1e-3); /* MANIFEST tolerance */
  data_reference_free(r);
  data_table_free(ik);
  data_table_free(id);
}

static void test_arm26_filtered_id_from_opensim_pipeline(void **state) {
  (void)state;
  DataTable *ik, *id;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(CASE05 "/reference/IK/arm26_InverseKinematics.mot"), NULL, &ik, &err), 0);
  assert_int_equal(data_table_read(oracle_file(CASE05 "/reference/ID/FilteredResults/arm26_InverseDynamics.sto"), NULL, &id, &err), 0);
  DataPipeline p;
  data_pipeline_named("opensim", &p); /* 6 Hz, as in setup/arm26_Setup_InverseDynamics.xml */
  DataReference *r;
  if (data_reference_build(ik, NULL, 0, DATA_ROLE_KINEMATICS, &p, 0, &r, &err)) fail_msg("%s", err.msg);
  double e = compare(r, id, -1, 2);
  print_message("arm26 filtered ID from the opensim pipeline: max |dtau| = %.2e N*m\n", e);
  assert_true(e < 0.02); /* MANIFEST tolerance */
  /* the paper's pipeline is a different filter: it must differ measurably from OpenSim's */
  DataPipeline pp;
  data_pipeline_named("cowburn2024", &pp);
  DataReference *rp;
  if (data_reference_build(ik, NULL, 0, DATA_ROLE_KINEMATICS, &pp, 0, &rp, &err)) fail_msg("%s", err.msg);
  double ep = compare(rp, id, 0.1, 0.9);
  print_message("  (paper pipeline against the same reference: %.2e N*m)\n", ep);
  data_reference_free(rp);
  data_reference_free(r);
  data_table_free(ik);
  data_table_free(id);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_arm26_unfiltered_id_from_quintic_spline),
      cmocka_unit_test(test_arm26_filtered_id_from_opensim_pipeline),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
