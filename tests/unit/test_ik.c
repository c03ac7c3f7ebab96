/* test_ik.c: inverse kinematics (ik.h) and the IK setup reader (osim_ik_setup.h): recovery of a
 * known pose, locked/clamped/coupled coordinates, missing markers, coordinate tasks, bad input,
 * and OpenSim's IK results of oracle cases 01 and 09 (skipped without the oracle). */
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
#include "hypoload/ik.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/osim_ik_setup.h"

/* A leg: a free pelvis, a clamped hip, a knee driving a coupled "patella" (beta = 0.5 knee), an
 * ankle locked at 0.1 rad. Markers: 4 pelvis, 2 thigh, 2 shank, 2 foot, 1 patella. */
#define OFF(nm, body, t) \
  "<PhysicalOffsetFrame name=\"" nm "\"><socket_parent>/bodyset/" body "</socket_parent><translation>" t \
  "</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>"
#define PIN(nm, parent, child, t, coord) \
  "<PinJoint name=\"" nm "\"><socket_parent_frame>" parent "_o</socket_parent_frame><socket_child_frame>" child \
  "_o</socket_child_frame><coordinates>" coord "</coordinates><frames>" OFF(parent "_o", parent, t) \
  OFF(child "_o", child, "0 0 0") "</frames></PinJoint>"
#define BODY(nm) "<Body name=\"" nm "\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>"
#define MK(nm, body, loc) \
  "<Marker name=\"" nm "\"><socket_parent_frame>/bodyset/" body "</socket_parent_frame><location>" loc "</location></Marker>"
static const char *leg_xml =
    "<OpenSimDocument Version=\"40000\"><Model name=\"leg\"><gravity>0 -9.81 0</gravity><Ground name=\"ground\"/>"
    "<BodySet><objects>" BODY("pelvis") BODY("thigh") BODY("shank") BODY("foot") BODY("patella") "</objects></BodySet>"
    "<JointSet><objects><FreeJoint name=\"free\"><socket_parent_frame>/ground</socket_parent_frame>"
    "<socket_child_frame>/bodyset/pelvis</socket_child_frame><coordinates><Coordinate name=\"rx\"/>"
    "<Coordinate name=\"ry\"/><Coordinate name=\"rz\"/><Coordinate name=\"tx\"/><Coordinate name=\"ty\"><default_value>0.9</default_value></Coordinate>"
    "<Coordinate name=\"tz\"/></coordinates></FreeJoint>"
    PIN("hip", "pelvis", "thigh", "0 -0.1 0.1", "<Coordinate name=\"hip\"><range>-0.5 1.0</range><clamped>true</clamped></Coordinate>")
    PIN("knee", "thigh", "shank", "0 -0.4 0", "<Coordinate name=\"knee\"><range>-2 0.2</range></Coordinate>")
    PIN("ankle", "shank", "foot", "0 -0.4 0", "<Coordinate name=\"ankle\"><default_value>0.1</default_value><locked>true</locked></Coordinate>")
    PIN("pat", "thigh", "patella", "0.05 -0.38 0", "<Coordinate name=\"beta\"/>")
    "</objects></JointSet><ConstraintSet><objects><CoordinateCouplerConstraint name=\"cc\">"
    "<independent_coordinate_names>knee</independent_coordinate_names><dependent_coordinate_name>beta</dependent_coordinate_name>"
    "<coupled_coordinates_function><LinearFunction><coefficients>0.5 0</coefficients></LinearFunction></coupled_coordinates_function>"
    "</CoordinateCouplerConstraint></objects></ConstraintSet><MarkerSet><objects>"
    MK("p1", "pelvis", "0.1 0 0.1") MK("p2", "pelvis", "0.1 0 -0.1") MK("p3", "pelvis", "-0.1 0.02 0") MK("p4", "pelvis", "0 0.15 0")
    MK("t1", "thigh", "0.05 -0.2 0.02") MK("t2", "thigh", "0 -0.3 0.06") MK("s1", "shank", "0.04 -0.1 0.03")
    MK("s2", "shank", "-0.03 -0.3 0.04") MK("f1", "foot", "0.15 -0.05 0") MK("f2", "foot", "-0.05 -0.05 0.03")
    MK("k1", "patella", "0.03 0.02 0") "</objects></MarkerSet></Model></OpenSimDocument>";

enum { NC = 10, NM = 11 };
static const char *mnames[NM] = {"p1", "p2", "p3", "p4", "t1", "t2", "s1", "s2", "f1", "f2", "k1"};

typedef struct {
  OsimModel *m;
  ModelTree *t;
  SxFunc *fk; /* marker positions */
  int body[NM];
  double loc[3 * NM];
} Leg;

static void leg_open(Leg *L) {
  HlError err;
  if (osim_read_memory(leg_xml, strlen(leg_xml), "leg.osim", &L->m, &err)) fail_msg("%s", err.msg);
  if (model_tree_new(L->m, &L->t, &err)) fail_msg("%s", err.msg);
  assert_int_equal(L->m->ncoords, NC);
  assert_int_equal(L->m->nmarkers, NM);
  for (int i = 0; i < NM; i++) {
    L->body[i] = L->m->markers[i].body;
    memcpy(L->loc + 3 * i, L->m->markers[i].location, sizeof(double[3]));
  }
  L->fk = model_station_func_new(L->t, NM, L->body, L->loc, &err);
  if (!L->fk) fail_msg("%s", err.msg);
}

static void leg_close(Leg *L) {
  sx_func_free(L->fk);
  model_tree_free(L->t);
  osim_free(L->m);
}

/* Marker positions at q (couplers applied to q first). */
static void leg_markers(const Leg *L, double *q, double *mk) {
  q[9] = 0.5 * q[7];
  double w[sx_func_work(L->fk)];
  const double *in[3] = {q, NULL, NULL};
  double *out[3] = {mk, NULL, NULL};
  sx_func_eval(L->fk, in, out, w);
}

static IkSolver *leg_solver(const Leg *L, int nct, const IkCoordTask *ct) {
  IkMarkerTask mt[NM];
  for (int i = 0; i < NM; i++) mt[i] = (IkMarkerTask){mnames[i], 1.0 + 0.5 * (i % 3)};
  IkTasks tk = {NM, mt, nct, ct, 0, 0, 0};
  IkSolver *s = NULL;
  HlError err;
  if (ik_new(L->t, &tk, &s, &err)) fail_msg("%s", err.msg);
  return s;
}

static void test_ik_recovers_a_pose_from_cold(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  IkSolver *s = leg_solver(&L, 0, NULL);
  assert_int_equal(ik_nfree(s), 8); /* 6 pelvis, hip, knee: ankle locked, beta coupled */
  assert_false(ik_is_free(s, 8));
  assert_false(ik_is_free(s, 9));
  /* a pose with the pelvis turned 160 degrees about the vertical: the cold restarts find it */
  double qt[NC] = {0.1, 2.8, -0.05, 0.3, 0.95, -0.2, 0.6, -1.1, 0.1, 0}, mk[3 * NM], q[NC];
  leg_markers(&L, qt, mk);
  IkFrameInfo info;
  assert_int_equal(ik_solve_frame(s, mk, NULL, q, 1, &info, NULL), HL_OK);
  assert_int_equal(info.status, 0);
  assert_int_equal(info.nmarkers, NM);
  for (int c = 0; c < NC; c++) assert_true(fabs(q[c] - qt[c]) < 1e-7);
  assert_true(info.rms < 1e-8);
  assert_true(info.max_marker >= 0 && info.max_marker < NM);
  double pos[3 * NM];
  ik_marker_positions(s, q, pos);
  for (int j = 0; j < 3 * NM; j++) assert_true(fabs(pos[j] - mk[j]) < 1e-8);
  ik_free(s);
  leg_close(&L);
}

/* A motion with noise, frame after frame (warm starts): close to the truth, the errors those of
 * the noise, and never worse than the true pose's own cost. */
static void test_ik_tracks_a_noisy_motion(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  IkSolver *s = leg_solver(&L, 0, NULL);
  double q[NC];
  srand(7);
  for (int k = 0; k < 40; k++) {
    double tt = 0.025 * k;
    double qt[NC] = {0.1 * sin(tt), 0.3 * tt, 0.05, tt, 0.9 + 0.02 * sin(6 * tt), 0.01, 0.4 * sin(4 * tt), -0.8 - 0.6 * sin(4 * tt), 0.1, 0};
    double mk[3 * NM];
    leg_markers(&L, qt, mk);
    for (int j = 0; j < 3 * NM; j++) mk[j] += 0.002 * ((double)rand() / RAND_MAX - 0.5);
    IkFrameInfo info, truth;
    assert_int_equal(ik_solve_frame(s, mk, NULL, q, k == 0, &info, NULL), HL_OK);
    ik_frame_errors(s, mk, NULL, qt, &truth);
    assert_int_equal(info.status, 0);
    assert_true(info.cost <= truth.cost * (1 + 1e-9));
    assert_true(info.rms < 0.002);
    for (int c = 0; c < NC; c++) assert_true(fabs(q[c] - qt[c]) < 0.03);
  }
  ik_free(s);
  leg_close(&L);
}

/* The clamped hip stays in its range when the markers ask for more; the knee (not clamped) may
 * leave its range. */
static void test_ik_keeps_clamped_coordinates_in_range(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  IkSolver *s = leg_solver(&L, 0, NULL);
  double qt[NC] = {0, 0, 0, 0, 0.9, 0, 1.4, 0.5, 0.1, 0}, mk[3 * NM], q[NC];
  leg_markers(&L, qt, mk);
  IkFrameInfo info;
  assert_int_equal(ik_solve_frame(s, mk, NULL, q, 1, &info, NULL), HL_OK);
  assert_true(q[6] <= 1.0 + 1e-12 && q[6] > 0.9);
  assert_true(info.rms > 1e-3); /* the pose cannot be reached */
  ik_free(s);
  leg_close(&L);
}

/* Missing markers drop out; with the thigh, shank and patella markers gone the knee is not
 * determined: the frame says so and keeps the start's knee. */
static void test_ik_missing_markers(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  IkSolver *s = leg_solver(&L, 0, NULL);
  double qt[NC] = {0.05, 0.2, 0, 0.1, 0.92, 0, 0.3, -0.7, 0.1, 0}, mk[3 * NM], q[NC];
  leg_markers(&L, qt, mk);
  mk[3 * 0 + 1] = NAN; /* p1 */
  IkFrameInfo info;
  assert_int_equal(ik_solve_frame(s, mk, NULL, q, 1, &info, NULL), HL_OK);
  assert_int_equal(info.nmarkers, NM - 1);
  assert_int_equal(info.status, 0);
  for (int c = 0; c < NC; c++) assert_true(fabs(q[c] - qt[c]) < 1e-6);
  for (int i = 4; i < NM; i++) mk[3 * i] = NAN;
  double before = q[7] = -0.2;
  assert_int_equal(ik_solve_frame(s, mk, NULL, q, 0, &info, NULL), HL_OK);
  assert_int_equal(info.nmarkers, 3);
  assert_true(info.status & IK_FRAME_UNDETERMINED);
  assert_true(fabs(q[7] - before) < 1e-9);
  ik_free(s);
  leg_close(&L);
}

/* A coordinate task pins the knee when no marker sees it; a manual value and a from_file value. */
static void test_ik_coordinate_tasks(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  IkCoordTask ct[2] = {{"knee", 10, IK_VALUE_MANUAL, -0.9}, {"hip", 10, IK_VALUE_FROM_FILE, 0}};
  IkSolver *s = leg_solver(&L, 2, ct);
  double qt[NC] = {0, 0, 0, 0, 0.9, 0, 0.3, -0.5, 0.1, 0}, mk[3 * NM], q[NC], ref[NC];
  leg_markers(&L, qt, mk);
  for (int i = 4; i < NM; i++) mk[3 * i + 2] = NAN;
  for (int c = 0; c < NC; c++) ref[c] = NAN;
  ref[6] = 0.25;
  IkFrameInfo info;
  assert_int_equal(ik_solve_frame(s, mk, ref, q, 1, &info, NULL), HL_OK);
  assert_int_equal(info.status, 0);
  assert_true(fabs(q[7] + 0.9) < 1e-9);
  assert_true(fabs(q[6] - 0.25) < 1e-9);
  assert_true(fabs(q[9] - 0.5 * q[7]) < 1e-12);
  assert_true(fabs(q[8] - 0.1) < 1e-15); /* locked at its default */
  ik_free(s);
  leg_close(&L);
}

static void test_ik_rejects_bad_tasks(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  IkMarkerTask mt[2] = {{"p1", 1}, {"nope", 1}};
  IkTasks tk = {2, mt, 0, NULL, 0, 0, 0};
  IkSolver *s = NULL;
  HlError err;
  assert_int_equal(ik_new(L.t, &tk, &s, &err), HL_ERR_REF);
  assert_non_null(strstr(err.msg, "'nope'"));
  assert_null(s);
  mt[1] = (IkMarkerTask){"p2", -1};
  assert_int_equal(ik_new(L.t, &tk, &s, &err), HL_ERR_INPUT);
  IkCoordTask ct = {"kneee", 1, IK_VALUE_DEFAULT, 0};
  mt[1].weight = 1;
  tk.ncoords = 1, tk.coords = &ct;
  assert_int_equal(ik_new(L.t, &tk, &s, &err), HL_ERR_REF);
  assert_non_null(strstr(err.msg, "'kneee'"));
  leg_close(&L);
}

/* A .trc in memory: the table solve, its time range, and a task marker missing from the file. */
static void test_ik_table_and_bad_trc(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  char trc[16384];
  size_t n = 0;
  n += (size_t)snprintf(trc + n, sizeof trc - n, "PathFileType\t4\t(X/Y/Z)\tleg.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                                                 "100\t100\t5\t%d\tmm\nFrame#\tTime", NM);
  for (int i = 0; i < NM; i++) n += (size_t)snprintf(trc + n, sizeof trc - n, "\t%s\t\t", mnames[i]);
  n += (size_t)snprintf(trc + n, sizeof trc - n, "\n\t");
  for (int i = 0; i < NM; i++) n += (size_t)snprintf(trc + n, sizeof trc - n, "\tX%d\tY%d\tZ%d", i + 1, i + 1, i + 1);
  n += (size_t)snprintf(trc + n, sizeof trc - n, "\n\n");
  for (int k = 0; k < 5; k++) {
    double qt[NC] = {0, 0.1 * k, 0, 0.01 * k, 0.9, 0, 0.2, -0.4 - 0.1 * k, 0.1, 0}, mk[3 * NM];
    leg_markers(&L, qt, mk);
    n += (size_t)snprintf(trc + n, sizeof trc - n, "%d\t%.3f", k + 1, 0.01 * k);
    for (int j = 0; j < 3 * NM; j++)
      n += k == 2 && j < 3 ? (size_t)snprintf(trc + n, sizeof trc - n, "\t") /* a gap: p1 missing */
                           : (size_t)snprintf(trc + n, sizeof trc - n, "\t%.6f", 1000 * mk[j]);
    n += (size_t)snprintf(trc + n, sizeof trc - n, "\n");
  }
  DataTable *t = NULL;
  HlError err;
  if (data_table_parse("leg.trc", trc, n, &(DataReadOptions){DATA_FMT_TRC, 0}, &t, &err)) fail_msg("%s", err.msg);
  IkSolver *s = leg_solver(&L, 0, NULL);
  IkResult *r = NULL;
  assert_int_equal(ik_solve_table(s, t, NULL, 0.005, 0.03, &r, &err), HL_OK);
  assert_int_equal(r->nframes, 3); /* 0.01, 0.02, 0.03 */
  assert_int_equal(r->info[1].nmarkers, NM - 1);
  for (size_t k = 0; k < 3; k++) assert_true(fabs(r->q[k * NC + 7] - (-0.5 - 0.1 * (double)k)) < 1e-5);
  assert_int_equal(ik_write_mot(s, r, "/nonexistent/dir/x.mot", &err), HL_ERR_IO);
  r = ik_result_free(r);
  assert_int_equal(ik_solve_table(s, t, NULL, 5, 6, &r, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "no frame in the time range"));
  ik_free(s);
  /* a task marker absent from the file */
  IkMarkerTask mt[1] = {{"k1", 1}};
  data_table_free(t);
  char *k1 = strstr(trc, "\tk1\t");
  assert_non_null(k1);
  memcpy(k1 + 1, "kx", 2);
  if (data_table_parse("leg.trc", trc, n, &(DataReadOptions){DATA_FMT_TRC, 0}, &t, &err)) fail_msg("%s", err.msg);
  IkTasks tk = {1, mt, 0, NULL, 0, 0, 0};
  assert_int_equal(ik_new(L.t, &tk, &s, &err), HL_OK);
  assert_int_equal(ik_solve_table(s, t, NULL, 1, 0, &r, &err), HL_ERR_REF);
  assert_string_equal(err.file, "leg.trc");
  assert_non_null(strstr(err.msg, "marker 'k1' of the IK tasks is not in the marker file"));
  ik_free(s);
  data_table_free(t);
  /* units other than mm, cm, m; a row with too many columns */
  char bad[512];
  snprintf(bad, sizeof bad, "PathFileType\t4\nDataRate\tUnits\n100\tin\nFrame#\tTime\ta\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n");
  assert_true(data_table_parse("bad.trc", bad, strlen(bad), &(DataReadOptions){DATA_FMT_TRC, 0}, &t, &err) < 0);
  assert_non_null(strstr(err.msg, "Units"));
  snprintf(bad, sizeof bad, "PathFileType\t4\nDataRate\tUnits\n100\tmm\nFrame#\tTime\ta\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\t4\t5\n");
  assert_true(data_table_parse("bad.trc", bad, strlen(bad), &(DataReadOptions){DATA_FMT_TRC, 0}, &t, &err) < 0);
  assert_non_null(strstr(err.msg, "ragged row"));
  leg_close(&L);
}

/* For k = 1, 2, ...: allocation k fails inside ik_new and the table solve; a clean error, no leak. */
static void test_ik_allocation_failures(void **state) {
  (void)state;
  Leg L;
  leg_open(&L);
  double qt[NC] = {0, 0.1, 0, 0, 0.9, 0, 0.2, -0.4, 0.1, 0}, mk[3 * NM];
  leg_markers(&L, qt, mk);
  const char *names[3 * NM];
  char buf[3 * NM][8];
  for (int j = 0; j < 3 * NM; j++) snprintf(buf[j], sizeof buf[j], "%s_%c", mnames[j / 3], "xyz"[j % 3]), names[j] = buf[j];
  DataTable *t = data_table_new(2, 3 * NM, names, NULL);
  assert_non_null(t);
  t->path = "mem.trc";
  t->time[0] = 0, t->time[1] = 0.01;
  for (int j = 0; j < 3 * NM; j++) data_table_col(t, (size_t)j)[0] = data_table_col(t, (size_t)j)[1] = mk[j];
  IkMarkerTask mt[NM];
  for (int i = 0; i < NM; i++) mt[i] = (IkMarkerTask){mnames[i], 1};
  IkTasks tk = {NM, mt, 0, NULL, 0, 0, 0};
  int ok = 0;
  for (long k = 1; k < 100000 && !ok; k++) {
    IkSolver *s = NULL;
    IkResult *r = NULL;
    HlError err;
    hl_alloc_fail_at(k);
    int st = ik_new(L.t, &tk, &s, &err);
    if (st == HL_OK) st = ik_solve_table(s, t, NULL, 1, 0, &r, &err);
    hl_alloc_fail_at(0);
    if (st == HL_OK) ok = 1, assert_int_equal(r->nframes, 2);
    else assert_true(st < 0);
    ik_result_free(r);
    ik_free(s);
  }
  assert_true(ok);
  data_table_free(t);
  leg_close(&L);
}

static const char *setup_xml =
    "<?xml version=\"1.0\"?><OpenSimDocument Version=\"30000\"><InverseKinematicsTool name=\"s1\">"
    "<model_file> leg.osim </model_file><constraint_weight>Inf</constraint_weight><accuracy>1e-005</accuracy>"
    "<IKTaskSet><objects><IKMarkerTask name=\"p1\"><apply>true</apply><weight>2</weight></IKMarkerTask>"
    "<IKMarkerTask name=\"p2\"><apply>false</apply><weight>1</weight></IKMarkerTask>"
    "<IKMarkerTask name=\"zz\"><weight>1</weight></IKMarkerTask>"
    "<IKCoordinateTask name=\"knee\"><apply>true</apply><weight>5</weight><value_type>manual_value</value_type><value>-0.3</value></IKCoordinateTask>"
    "</objects></IKTaskSet><marker_file>trials/walk.trc</marker_file><coordinate_file></coordinate_file>"
    "<time_range> 0.4 1.6</time_range><output_motion_file>/abs/out.mot</output_motion_file></InverseKinematicsTool></OpenSimDocument>";

static void test_ik_setup_reader(void **state) {
  (void)state;
  OsimIkSetup *su = NULL;
  HlError err;
  if (osim_ik_setup_read_memory(setup_xml, strlen(setup_xml), "dir/Setup_IK.xml", &su, &err)) fail_msg("%s", err.msg);
  assert_string_equal(su->name, "s1");
  assert_string_equal(su->model_file, "dir/leg.osim");
  assert_string_equal(su->marker_file, "dir/trials/walk.trc");
  assert_null(su->coordinate_file);
  assert_string_equal(su->output_motion_file, "/abs/out.mot");
  assert_true(isinf(su->constraint_weight));
  assert_true(fabs(su->accuracy - 1e-5) < 1e-20);
  assert_true(su->time_range[0] == 0.4 && su->time_range[1] == 1.6);
  assert_int_equal(su->ntasks, 4);
  assert_true(su->tasks[0].is_marker && su->tasks[0].apply && su->tasks[0].weight == 2);
  assert_false(su->tasks[1].apply);
  assert_false(su->tasks[3].is_marker);
  assert_int_equal(su->tasks[3].value_type, OSIM_IK_MANUAL_VALUE);
  /* to solver tasks: p2 not applied, zz not in the model (skipped), knee manual */
  Leg L;
  leg_open(&L);
  Arena a;
  arena_init(&a);
  IkTasks tk;
  const char **sk;
  int nsk;
  assert_int_equal(ik_tasks_from_osim(L.m, su->file, su->tasks, su->ntasks, &a, &tk, &sk, &nsk, &err), HL_OK);
  assert_int_equal(tk.nmarkers, 1);
  assert_int_equal(nsk, 1);
  assert_string_equal(sk[0], "zz");
  assert_int_equal(tk.ncoords, 1);
  assert_int_equal(tk.coords[0].kind, IK_VALUE_MANUAL);
  assert_true(tk.coords[0].value == -0.3);
  arena_free(&a);
  leg_close(&L);
  osim_ik_setup_free(su);
  /* bad input: a value type, a weight, a time range, not an IK setup */
  const char *bad[] = {
      "<OpenSimDocument><InverseKinematicsTool><IKTaskSet><objects><IKCoordinateTask name=\"k\"><value_type>guess</value_type>"
      "</IKCoordinateTask></objects></IKTaskSet></InverseKinematicsTool></OpenSimDocument>",
      "<OpenSimDocument><InverseKinematicsTool><IKTaskSet><objects><IKMarkerTask name=\"k\"><weight>-1</weight>"
      "</IKMarkerTask></objects></IKTaskSet></InverseKinematicsTool></OpenSimDocument>",
      "<OpenSimDocument><InverseKinematicsTool><time_range>2 1</time_range></InverseKinematicsTool></OpenSimDocument>",
      "<OpenSimDocument><ScaleTool/></OpenSimDocument>",
      "<OpenSimDocument><InverseKinematicsTool>",
  };
  const char *want[] = {"value_type 'guess'", "weight -1", "time range 2 1", "expected an <InverseKinematicsTool>", "malformed XML"};
  for (int i = 0; i < 5; i++) {
    assert_true(osim_ik_setup_read_memory(bad[i], strlen(bad[i]), "bad.xml", &su, &err) < 0);
    assert_null(su);
    if (!strstr(err.msg, want[i])) fail_msg("case %d: %s", i, err.msg);
    assert_non_null(strstr(err.msg, "bad.xml"));
  }
}

/* ---- OpenSim's IK (oracle) ------------------------------------------------------------------ */
/* Solves a case as its setup says and compares with OpenSim's .mot: per coordinate RMS (degrees
 * for rotations, mm for translations) under the limits, and per frame the weighted objective no
 * larger than at OpenSim's pose (marker errors no larger than OpenSim's). */
static void oracle_case(const char *model_rel, const char *setup_rel, const char *trc_rel, const char *ref_rel, double deg_lim,
                        double mm_lim) {
  const char *model = oracle_file(model_rel), *setup = oracle_file(setup_rel), *refp = oracle_file(ref_rel);
  const char *trcp = oracle_file(trc_rel);
  OsimIkSetup *su = NULL;
  OsimModel *m = NULL;
  ModelTree *t = NULL;
  DataTable *trc = NULL, *ref = NULL;
  HlError err;
  if (osim_ik_setup_read_file(setup, &su, &err)) fail_msg("%s", err.msg);
  if (osim_read_file(model, &m, &err) || model_tree_new(m, &t, &err)) fail_msg("%s", err.msg);
  if (data_table_read(trcp, NULL, &trc, &err) || data_table_read(refp, NULL, &ref, &err)) fail_msg("%s", err.msg);
  Arena a;
  arena_init(&a);
  IkTasks tk;
  if (ik_tasks_from_osim(m, su->file, su->tasks, su->ntasks, &a, &tk, NULL, NULL, &err)) fail_msg("%s", err.msg);
  IkSolver *s = NULL;
  IkResult *r = NULL;
  if (ik_new(t, &tk, &s, &err) || ik_solve_table(s, trc, NULL, su->time_range[0], su->time_range[1], &r, &err))
    fail_msg("%s", err.msg);
  assert_int_equal(r->nframes, ref->nrows);
  assert_int_equal(r->nundetermined, 0);
  assert_int_equal(r->nunconverged, 0);
  int n = m->ncoords;
  double qo[n], worst_deg = 0, worst_mm = 0;
  for (int c = 0; c < n; c++) {
    long k = data_table_find(ref, m->coords[c].name);
    assert_true(k >= 0);
    double ss = 0;
    for (size_t f = 0; f < r->nframes; f++) {
      double d = r->q[f * (size_t)n + c] - data_table_col(ref, (size_t)k)[f];
      ss += d * d;
    }
    double rms = sqrt(ss / (double)r->nframes);
    if (m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL) worst_mm = fmax(worst_mm, 1000 * rms);
    else worst_deg = fmax(worst_deg, rms * 180 / M_PI);
  }
  print_message("worst coordinate RMS against OpenSim: %.4f deg, %.4f mm\n", worst_deg, worst_mm);
  assert_true(worst_deg < deg_lim);
  assert_true(worst_mm < mm_lim);
  /* marker errors: our objective at our pose against the objective at OpenSim's pose */
  int nm = ik_nmarkers(s);
  double mk[3 * nm + 1];
  long col[3 * nm + 1];
  for (int i = 0; i < nm; i++)
    for (int ax = 0; ax < 3; ax++) {
      char b[300];
      snprintf(b, sizeof b, "%s_%c", ik_marker_name(s, i), "xyz"[ax]);
      col[3 * i + ax] = data_table_find(trc, b);
    }
  double ours = 0, theirs = 0;
  for (size_t f = 0; f < r->nframes; f++) {
    size_t row = 0;
    while (row < trc->nrows && fabs(trc->time[row] - r->time[f]) > 1e-9) row++;
    assert_true(row < trc->nrows);
    for (int j = 0; j < 3 * nm; j++) mk[j] = data_table_col(trc, (size_t)col[j])[row];
    for (int c = 0; c < n; c++) qo[c] = data_table_col(ref, (size_t)data_table_find(ref, m->coords[c].name))[f];
    IkFrameInfo os;
    ik_frame_errors(s, mk, NULL, qo, &os);
    assert_true(r->info[f].cost <= os.cost * (1 + 1e-6));
    ours += r->info[f].rms, theirs += os.rms;
  }
  print_message("mean marker RMS: hypoload %.6f m, OpenSim's pose %.6f m\n", ours / (double)r->nframes,
                theirs / (double)r->nframes);
  ik_result_free(r);
  ik_free(s);
  arena_free(&a);
  data_table_free(trc), data_table_free(ref);
  model_tree_free(t);
  osim_free(m);
  osim_ik_setup_free(su);
}

static void test_ik_oracle_gait2354_walk(void **state) {
  (void)state;
  oracle_case("09_gait2354_scale_ik/reference/subject01_simbody.osim", "09_gait2354_scale_ik/setup/subject01_Setup_IK.xml",
              "09_gait2354_scale_ik/input/subject01_walk1.trc",              "09_gait2354_scale_ik/reference/subject01_walk1_ik.mot", 0.1, 0.1);
}

static void test_ik_oracle_gait10dof_walk(void **state) {
  (void)state;
  /* the setup's model and marker files sit elsewhere in the oracle's layout (model/, input/) */
  oracle_case("01_gait10dof18musc_walk/model/subject01.osim", "01_gait10dof18musc_walk/setup/walk_Setup_IK.xml",
              "01_gait10dof18musc_walk/input/subject01_walk.trc",              "01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot", 0.1, 0.1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ik_recovers_a_pose_from_cold),
      cmocka_unit_test(test_ik_tracks_a_noisy_motion),
      cmocka_unit_test(test_ik_keeps_clamped_coordinates_in_range),
      cmocka_unit_test(test_ik_missing_markers),
      cmocka_unit_test(test_ik_coordinate_tasks),
      cmocka_unit_test(test_ik_rejects_bad_tasks),
      cmocka_unit_test(test_ik_table_and_bad_trc),
      cmocka_unit_test(test_ik_allocation_failures),
      cmocka_unit_test(test_ik_setup_reader),
      cmocka_unit_test(test_ik_oracle_gait2354_walk),
      cmocka_unit_test(test_ik_oracle_gait10dof_walk),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
