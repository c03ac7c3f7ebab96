#define _XOPEN_SOURCE 700 /* nftw */
/* test_data_table.c: reading OpenSim .mot/.sto (both header dialects), .trc and CSV; every
 * oracle file; error messages with file, line and column. */
#include <ftw.h>
#include <sys/stat.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/data.h"

#define ORACLE ""

static DataTable *parse(const char *name, const char *text, HlError *err) {
  DataTable *t = NULL;
  int st = data_table_parse(name, text, strlen(text), NULL, &t, err);
  if (st) assert_null(t);
  return t;
}

static void expect_error(const char *name, const char *text, const char *msg) {
  HlError err = {0};
  DataTable *t = parse(name, text, &err);
  if (t) fail_msg("expected an error for %s", name);
  if (!strstr(err.msg, msg)) fail_msg("message '%s' lacks '%s'", err.msg, msg);
  assert_true(err.code < 0);
}

static size_t oracle_files;
static int visit(const char *path, const struct stat *sb, int type, struct FTW *ftw) {
  (void)sb;
  (void)ftw;
  if (type != FTW_F) return 0;
  const char *dot = strrchr(path, '.');
  if (!dot || (strcmp(dot, ".mot") && strcmp(dot, ".sto") && strcmp(dot, ".trc"))) return 0;
  DataTable *t = NULL;
  HlError err = {0};
  if (data_table_read(path, NULL, &t, &err)) fail_msg("%s", err.msg);
  assert_true(t->nrows > 0 && t->ncols > 0);
  for (size_t r = 1; r < t->nrows; r++) assert_true(t->time[r] > t->time[r - 1]);
  for (size_t i = 0; i < t->nrows * t->ncols; i++) assert_true(isfinite(t->data[i]));
  data_table_free(t);
  oracle_files++;
  return 0;
}

static void test_every_oracle_table_reads(void **state) {
  (void)state;
  assert_int_equal(nftw(oracle_file(ORACLE), visit, 16, FTW_PHYS), 0);
  print_message("read %zu oracle tables\n", oracle_files);
  assert_true(oracle_files >= 28);
}

static void test_case01_ik_and_grf_contents(void **state) {
  (void)state;
  DataTable *t;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(ORACLE "/01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot"), NULL, &t, &err), 0);
  assert_int_equal(t->nrows, 151);
  assert_int_equal(t->ncols, 10);
  assert_int_equal(t->header, DATA_HDR_STORAGE);
  assert_int_equal(t->in_degrees, 1);
  long c = data_table_find(t, "knee_angle_r");
  assert_true(c >= 0);
  assert_string_equal(t->units[c], "rad");
  /* first row: knee_angle_r = -5.12860733 deg */
  assert_true(fabs(data_table_col(t, (size_t)c)[0] - (-5.12860733 * M_PI / 180)) < 1e-15);
  long tx = data_table_find(t, "pelvis_tx");
  assert_string_equal(t->units[tx], "m");
  assert_true(fabs(data_table_col(t, (size_t)tx)[0] - 0.61213494) < 1e-15); /* not converted */
  assert_true(fabs(t->time[1] - 0.01666667) < 1e-17);
  data_table_free(t);
  /* GRF: header lines end in tabs; inDegrees=yes does not touch forces */
  assert_int_equal(data_table_read(oracle_file(ORACLE "/01_gait10dof18musc_walk/input/subject01_walk_grf.mot"), NULL, &t, &err), 0);
  assert_int_equal(t->nrows, 1501);
  assert_int_equal(t->ncols, 18);
  c = data_table_find(t, "ground_force_vy");
  assert_string_equal(t->units[c], "N");
  assert_true(fabs(data_table_col(t, (size_t)c)[0] - 745.4661142) < 1e-12);
  assert_string_equal(t->units[data_table_find(t, "ground_torque_y")], "N*m");
  assert_string_equal(t->units[data_table_find(t, "1_ground_force_px")], "m");
  data_table_free(t);
  /* SIMM dialect, space-padded labels */
  assert_int_equal(data_table_read(oracle_file(ORACLE "/03_joint_reaction_gait2392/input/subject01_walk1_grf.mot"), NULL, &t, &err), 0);
  assert_int_equal(t->header, DATA_HDR_SIMM);
  assert_int_equal(t->nrows, 9009);
  assert_true(data_table_find(t, "right_foot_force_vy") == 1);
  data_table_free(t);
  /* .trc in mm, converted to m */
  assert_int_equal(data_table_read(oracle_file(ORACLE "/01_gait10dof18musc_walk/input/subject01_walk.trc"), NULL, &t, &err), 0);
  assert_int_equal(t->header, DATA_HDR_TRC);
  assert_int_equal(t->ncols, 41 * 3);
  c = data_table_find(t, "R.ASIS_x");
  assert_true(c == 0);
  assert_true(fabs(data_table_col(t, 0)[0] - 0.61724762) < 1e-15);
  data_table_free(t);
}

static void test_crlf_tabs_spaces_and_headerless(void **state) {
  (void)state;
  HlError err;
  DataTable *t = parse("a.mot",
                       "Coordinates\r\nversion=1\r\nnRows=2\r\nnColumns=3\r\ninDegrees=yes\r\nendheader\r\n"
                       "time\tknee_angle_r\tpelvis_ty\r\n0.0   90 \t 1.0\r\n0.01\t180\t1.5\r\n",
                       &err);
  assert_non_null(t);
  assert_int_equal(t->nrows, 2);
  assert_true(fabs(data_table_col(t, 0)[1] - M_PI) < 1e-15);
  assert_true(fabs(data_table_col(t, 1)[1] - 1.5) < 1e-15);
  int crlf = 0;
  for (size_t i = 0; i < t->nnotes; i++) crlf |= strstr(t->notes[i], "CRLF") != NULL;
  assert_true(crlf);
  data_table_free(t);
  /* no header at all, space separated, trailing spaces */
  t = parse("b.sto", "time a b   \n0 1 2\n1 3 4  \n\n", &err);
  assert_non_null(t);
  assert_int_equal(t->header, DATA_HDR_NONE);
  assert_int_equal(t->ncols, 2);
  data_table_free(t);
  /* CSV with quoted labels */
  t = parse("c.csv", "\"time\",\"x\",\"y\"\n0,1.5,2\n0.5,-1e-3,4E2\n", &err);
  assert_non_null(t);
  assert_string_equal(t->names[1], "y");
  assert_true(fabs(data_table_col(t, 1)[1] - 400) < 1e-12);
  data_table_free(t);
  /* byte-order mark and CR-only line endings */
  t = parse("bom.csv", "\xEF\xBB\xBFtime,x\n0,1\n1,2\n", &err);
  if (!t) fail_msg("%s", err.msg);
  assert_string_equal(t->names[0], "x");
  data_table_free(t);
  t = parse("mac.mot", "T\rendheader\rtime\tx\r0\t1\r1\t2\r", &err);
  if (!t) fail_msg("%s", err.msg);
  assert_int_equal(t->nrows, 2);
  data_table_free(t);
  /* keep_degrees */
  DataReadOptions o = {DATA_FMT_AUTO, 1};
  const char *s = "x\nendheader\ntime\thip\n0\t45\n";
  assert_int_equal(data_table_parse("d.mot", s, strlen(s), &o, &t, &err), 0);
  data_table_free(t);
}

static void test_opensim4_headers_and_missing_trailing_columns(void **state) {
  (void)state;
  HlError err;
  /* OpenSim 4 STOFileAdapter header with a Vec3 table */
  DataTable *t = parse("markers.sto",
                       "DataRate=100.000000\nDataType=Vec3\nversion=3\nOpenSimVersion=4.1\nendheader\n"
                       "time\tASIS\tKNEE\n0\t1,2,3\t4,5,6\n0.01\t1.5,2.5,3.5\t4,5,6.5\n",
                       &err);
  if (!t) fail_msg("%s", err.msg);
  assert_int_equal(t->ncols, 6);
  assert_string_equal(t->names[2], "ASIS_z");
  assert_string_equal(t->names[3], "KNEE_x");
  assert_true(data_table_col(t, 5)[1] == 6.5);
  data_table_free(t);
  /* version=2 style keys are kept as metadata */
  t = parse("v2.sto", "Results\nversion=2\nnRows=1\nnColumns=2\ninDegrees=no\nendheader\ntime\tx\n0\t1\n", &err);
  assert_non_null(t);
  assert_string_equal(t->keys[0], "version");
  assert_string_equal(t->values[0], "2");
  data_table_free(t);
  /* every row lacks the last label's values: the column is dropped with a note */
  t = parse("short.mot", "T\nendheader\ntime\ta\tb\tc\n0\t1\t2\n0.1\t1\t2\n", &err);
  if (!t) fail_msg("%s", err.msg);
  assert_int_equal(t->ncols, 2);
  int noted = 0;
  for (size_t i = 0; i < t->nnotes; i++) noted |= strstr(t->notes[i], "missing trailing columns") != NULL;
  assert_true(noted);
  data_table_free(t);
  /* ...but rows of different lengths are ragged */
  expect_error("rag2.mot", "T\nendheader\ntime\ta\tb\tc\n0\t1\t2\n0.1\t1\t2\t3\n",
               "rag2.mot:5:9: ragged row: more values than the 3 of the first row");
  expect_error("dt.sto", "DataType=Mat33\nendheader\ntime\tR\n0\t1\n", "DataType=Mat33 is not supported");
}

static void test_trc_gaps_and_missing_trailing_columns(void **state) {
  (void)state;
  HlError err;
  DataTable *t = parse("m.trc",
                       "PathFileType\t4\t(X/Y/Z)\tm.trc\n"
                       "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                       "100\t100\t3\t2\tmm\n"
                       "Frame#\tTime\tA\t\t\tB\t\t\n"
                       "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                       "\n"
                       "1\t0\t1\t2\t3\t4\t5\t6\n"
                       "2\t0.01\t1\t\t3\t4\t5\t6\n"
                       "3\t0.02\t1\t2\t3\t4\n",
                       &err);
  assert_non_null(t);
  assert_int_equal(t->ncols, 6);
  assert_string_equal(t->names[4], "B_y");
  assert_true(isnan(data_table_col(t, 1)[1]));
  assert_true(isnan(data_table_col(t, 5)[2]));
  assert_true(fabs(data_table_col(t, 5)[0] - 0.006) < 1e-15);
  assert_int_equal(t->ngaps, 3);
  data_table_free(t);
}

static void test_errors_name_file_line_column(void **state) {
  (void)state;
  expect_error("bad.mot", "T\nendheader\ntime\ta\tb\n0\t1\t2\n0.1\t1.x\t2\n", "bad.mot:5:5: malformed number '1.x' in column 'a'");
  expect_error("rag.mot", "T\nendheader\ntime\ta\tb\n0\t1\t2\n0.1\t1\n", "rag.mot:5:6: ragged row: 2 values, expected 3");
  expect_error("long.mot", "T\nendheader\ntime a b\n0 1 2 3\n", "long.mot:4:7: ragged row: more values");
  expect_error("dup.mot", "T\nendheader\ntime\ta\ta\n0\t1\t2\n", "dup.mot:3:8: duplicate column label 'a'");
  expect_error("noend.mot", "T\nversion=1\nx\n", "missing 'endheader'");
  expect_error("nolab.mot", "T\nendheader\n\n", "missing column labels");
  expect_error("notime.mot", "T\nendheader\nframe\ta\n0\t1\n", "notime.mot:3:1: expected 'time' as the first column label");
  expect_error("back.mot", "T\nendheader\ntime\ta\n0\t1\n0.2\t1\n0.1\t1\n", "back.mot:6:1: time 0.1 does not increase");
  expect_error("same.mot", "T\nendheader\ntime\ta\n0\t1\n0\t1\n", "same.mot:5:1: time 0 does not increase");
  expect_error("nan.mot", "T\nendheader\ntime\ta\n0\tNaN\n", "nan.mot:4:3: non-finite value 'NaN' in column 'a'");
  expect_error("inf.mot", "T\nendheader\ntime\ta\n0\t-inf\n", "non-finite value '-inf'");
  expect_error("empty.mot", "T\nendheader\ntime\ta\n", "no data rows");
  expect_error("u.trc", "PathFileType\t4\nUnits\nfurlong\n", "unknown marker Units 'furlong'");
  expect_error("dupm.trc", "PathFileType\t4\nUnits\nmm\nFrame#\tTime\tA\t\t\tA\t\t\n\t\tX1\n1\t0\t1\t2\t3\t4\t5\t6\n",
               "duplicate marker name 'A'");
  /* 20,000 labels: the duplicate check is O(n log n); the repeat is reported where it occurs */
  enum { NC = 20000 };
  static char big[NC * 12 + 200];
  size_t k = (size_t)sprintf(big, "T\nendheader\ntime");
  for (int c = 0; c < NC; c++) k += (size_t)sprintf(big + k, "\tc%d", c == NC - 1 ? 17 : c);
  k += (size_t)sprintf(big + k, "\n0");
  for (int c = 0; c < NC; c++) k += (size_t)sprintf(big + k, "\t1");
  sprintf(big + k, "\n");
  HlError e2;
  DataTable *tb = parse("wide.mot", big, &e2);
  assert_null(tb);
  assert_non_null(strstr(e2.msg, "duplicate column label 'c17' (also column 19)"));
  DataTable *t;
  HlError err;
  assert_int_equal(data_table_read("/nonexistent/x.mot", NULL, &t, &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "/nonexistent/x.mot: cannot open"));
}

static void test_unit_guesses(void **state) {
  (void)state;
  struct { const char *name; int deg; const char *unit; int angle; } cases[] = {
      {"knee_angle_r", 1, "rad", 1},        {"knee_angle_r", 0, "", 0},
      {"pelvis_tx", 1, "m", 0},             {"pelvis_ty_u", 1, "m/s", 0},
      {"q1_u", 1, "rad/s", 1},              {"ground_force_vy", 1, "N", 0},
      {"1_ground_force_px", 1, "m", 0},     {"ground_torque_z", 1, "N*m", 0},
      {"knee_angle_r_moment", 0, "N*m", 0}, {"pelvis_tx_force", 0, "N", 0},
      {"soleus_r/activation", 1, "", 0},    {"/jointset/hip_r/hip_flexion_r/speed", 1, "rad/s", 1},
  };
  for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
    int ang = -1;
    const char *u = data_guess_unit(cases[i].name, cases[i].deg, &ang);
    if (strcmp(u, cases[i].unit) || ang != cases[i].angle)
      fail_msg("%s (inDegrees %d): got '%s' angle %d", cases[i].name, cases[i].deg, u, ang);
  }
}

static void test_numbers_parse_exactly(void **state) {
  (void)state;
  const char *vals[] = {"0.00833313", "-118.06064245", "1e-300", "123456789012345678901234",
                        "0.58892929000000004969", "2.5E+3", "+7", ".5", "-0.000000001"};
  char buf[512];
  for (size_t i = 0; i < sizeof vals / sizeof *vals; i++) {
    snprintf(buf, sizeof buf, "T\nendheader\ntime\tx\n0\t%s\n", vals[i]);
    HlError err;
    DataTable *t = parse("n.sto", buf, &err);
    if (!t) fail_msg("%s", err.msg);
    assert_true(data_table_col(t, 0)[0] == strtod(vals[i], NULL)); /* correctly rounded */
    data_table_free(t);
  }
}

static void test_write_then_read_roundtrip(void **state) {
  (void)state;
  const char *names[] = {"hip_flexion_r", "ground_force_vy"};
  const char *units[] = {"rad", "N"};
  DataTable *t = data_table_new(3, 2, names, units);
  assert_non_null(t);
  for (int i = 0; i < 3; i++) {
    t->time[i] = 0.1 * i;
    t->data[i] = 0.3 * i - 0.123456789012345;
    t->data[3 + i] = 700 + i;
  }
  char path[] = "/tmp/hl_data_rtXXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  char sto[64];
  snprintf(sto, sizeof sto, "%s.sto", path);
  HlError err;
  for (int deg = 0; deg <= 1; deg++) {
    assert_int_equal(data_table_write(t, sto, deg, &err), 0);
    DataTable *r;
    assert_int_equal(data_table_read(sto, NULL, &r, &err), 0);
    assert_int_equal(r->nrows, 3);
    for (int i = 0; i < 3; i++) {
      assert_true(fabs(r->data[i] - t->data[i]) < 1e-15);
      assert_true(r->data[3 + i] == t->data[3 + i]);
    }
    data_table_free(r);
  }
  unlink(sto);
  /* .trc round trip, with a gap (the oracle's markers: the next test) */
  const char *mn[] = {"A_x", "A_y", "A_z"};
  DataTable *m = data_table_new(2, 3, mn, NULL);
  m->time[1] = 0.01;
  m->data[0] = 0.5;
  m->data[1] = NAN;
  m->data[2] = -0.25;
  char trc[64];
  snprintf(trc, sizeof trc, "%s.trc", path);
  assert_int_equal(data_table_write(m, trc, 0, &err), 0);
  DataTable *r;
  if (data_table_read(trc, NULL, &r, &err)) fail_msg("%s", err.msg);
  assert_int_equal(r->ncols, 3);
  assert_true(r->data[0] == 0.5 && isnan(r->data[1]) && r->data[2] == -0.25);
  data_table_free(r);
  data_table_free(m);
  const char *bad[] = {"A_x", "B_y", "A_z"};
  m = data_table_new(1, 3, bad, NULL);
  assert_int_equal(data_table_write(m, trc, 0, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "column 'B_y': expected <marker>_y"));
  data_table_free(m);
  unlink(trc);
  unlink(path);
  data_table_free(t);
}

/* The oracle's markers through write and read. Its own test, and the oracle file named before
 * anything is allocated: without the oracle it is skipped and leaves nothing behind. */
static void test_oracle_markers_write_then_read(void **state) {
  (void)state;
  const char *src = oracle_file(ORACLE "/01_gait10dof18musc_walk/input/subject01_walk.trc");
  char path[] = "/tmp/hl_data_otXXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  char trc[64];
  snprintf(trc, sizeof trc, "%s.trc", path);
  HlError err;
  DataTable *o, *r;
  assert_int_equal(data_table_read(src, NULL, &o, &err), 0);
  assert_int_equal(data_table_write(o, trc, 0, &err), 0);
  assert_int_equal(data_table_read(trc, NULL, &r, &err), 0);
  assert_int_equal(r->nrows, o->nrows);
  assert_string_equal(r->names[122], o->names[122]);
  for (size_t i = 0; i < o->nrows * o->ncols; i++) assert_true(fabs(r->data[i] - o->data[i]) < 1e-15);
  data_table_free(r);
  data_table_free(o);
  unlink(trc);
  unlink(path);
}

static void test_allocation_failures_are_clean(void **state) {
  (void)state;
  const char *s = "T\nversion=1\ninDegrees=yes\nendheader\ntime\ta\tb\n0\t1\t2\n0.1\t1\t2\n";
  for (long k = 1; k < 60; k++) {
    DataTable *t = NULL;
    HlError err;
    hl_alloc_fail_at(k);
    int st = data_table_parse("f.mot", s, strlen(s), NULL, &t, &err);
    hl_alloc_fail_at(0);
    if (st == 0) {
      data_table_free(t);
      break;
    }
    assert_int_equal(st, HL_ERR_NOMEM);
    assert_null(t);
  }
}

/* Truncated and corrupted copies of real files, each in an allocation of exactly its length
 * (ASan reports any read past it): parse or fail cleanly, never crash. */
static void test_truncated_and_corrupted_files_fail_cleanly(void **state) {
  (void)state;
  const char *files[] = {oracle_file(ORACLE "/05_arm26_elbow_flex/reference/IK/arm26_InverseKinematics.mot"),
                         oracle_file(ORACLE "/05_arm26_elbow_flex/input/arm26_elbow_flex.trc"),
                         oracle_file(ORACLE "/01_gait10dof18musc_walk/reference/ID/subject01_walk_ID.sto")};
  uint64_t r = 99;
  for (size_t f = 0; f < 3; f++) {
    FILE *fp = fopen(files[f], "rb");
    assert_non_null(fp);
    static char text[40000];
    size_t len = fread(text, 1, sizeof text, fp);
    fclose(fp);
    for (int k = 0; k < 300; k++) {
      r = r * 6364136223846793005ull + 1442695040888963407ull;
      size_t cut = (size_t)(r >> 33) % (len + 1);
      char *copy = hl_malloc(cut ? cut : 1);
      memcpy(copy, text, cut);
      if (k % 2) /* corrupt a few bytes too */
        for (int j = 0; j < 3 && cut; j++) {
          r = r * 6364136223846793005ull + 1442695040888963407ull;
          copy[(r >> 20) % cut] = "\t\n\r .-e,x9\"NaN"[(r >> 40) % 14];
        }
      DataTable *t = NULL;
      HlError err = {0};
      int st = data_table_parse(files[f], copy, cut, NULL, &t, &err);
      if (st) {
        assert_null(t);
        assert_non_null(strstr(err.msg, files[f]));
      } else {
        assert_true(t->nrows > 0);
        data_table_free(t);
      }
      hl_free(copy);
    }
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_every_oracle_table_reads),
      cmocka_unit_test(test_case01_ik_and_grf_contents),
      cmocka_unit_test(test_crlf_tabs_spaces_and_headerless),
      cmocka_unit_test(test_opensim4_headers_and_missing_trailing_columns),
      cmocka_unit_test(test_trc_gaps_and_missing_trailing_columns),
      cmocka_unit_test(test_errors_name_file_line_column),
      cmocka_unit_test(test_unit_guesses),
      cmocka_unit_test(test_numbers_parse_exactly),
      cmocka_unit_test(test_write_then_read_roundtrip),
      cmocka_unit_test(test_oracle_markers_write_then_read),
      cmocka_unit_test(test_allocation_failures_are_clean),
      cmocka_unit_test(test_truncated_and_corrupted_files_fail_cleanly),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
