/* test_fuzz_regressions_io.c: hostile model and data inputs (docs/TESTING.md, "Model and data
 * inputs"). The libFuzzer harnesses in fuzz/io/ found no crash in the time they ran; these
 * cases pin down, deterministically and under ASan+UBSan in `make test`, the inputs the fuzzing
 * brief names: zero-length files, BOMs, invalid UTF-8, NaN/Inf, deep XML nesting, huge
 * attribute values, entity tricks, headers that lie about their size, very many columns and
 * rows. Each must give a status and a message naming the file and line, never a crash. */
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

#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"

/* A growing text buffer for generated inputs. */
typedef struct { char *s; size_t n, cap; } Buf;
static void put(Buf *b, const char *fmt, ...) {
  va_list ap;
  for (;;) {
    va_start(ap, fmt);
    int k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? b->cap - b->n : 0, fmt, ap);
    va_end(ap);
    if (b->s && (size_t)k < b->cap - b->n) { b->n += (size_t)k; return; }
    b->cap = (b->cap + (size_t)k + 1) * 2;
    b->s = realloc(b->s, b->cap);
    assert_non_null(b->s);
  }
}

static int osim_mem(const char *x, size_t n, HlError *err) {
  OsimModel *m = NULL;
  int st = osim_read_memory(x, n, "f.osim", &m, err);
  if (st == HL_OK) {
    ModelTree *t = NULL;
    HlError me;
    if (model_tree_new(m, &t, &me) == 0) model_tree_free(t);
  }
  osim_free(m);
  return st;
}

static int table_mem(const char *name, const char *x, size_t n, DataTable **t, HlError *err) {
  *t = NULL;
  return data_table_parse(name, x, n, NULL, t, err);
}

#define HEAD "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/>"
#define TAIL "</Model></OpenSimDocument>"

/* ---- .osim ------------------------------------------------------------------------------ */
static void test_osim_empty_and_garbage(void **state) {
  (void)state;
  HlError err;
  assert_int_equal(osim_mem("", 0, &err), HL_ERR_SYNTAX);
  assert_non_null(strstr(err.msg, "f.osim:"));
  assert_non_null(strstr(err.msg, "empty"));
  assert_int_equal(osim_mem("\0\0\0\0", 4, &err), HL_ERR_SYNTAX);
  assert_int_equal(osim_mem("<a>", 3, &err), HL_ERR_SYNTAX);
  /* valid XML that is no model */
  assert_true(osim_mem("<a/>", 4, &err) < 0);
  assert_true(strstr(err.msg, "f.osim") != NULL);
}

static void test_osim_bom_and_utf8(void **state) {
  (void)state;
  HlError err;
  const char *bom = "\xef\xbb\xbf" HEAD TAIL;
  assert_int_equal(osim_mem(bom, strlen(bom), &err), HL_OK);
  const char *bad = "<OpenSimDocument Version=\"40000\"><Model name=\"\xff\xfe\"><Ground name=\"ground\"/>" TAIL;
  assert_int_equal(osim_mem(bad, strlen(bad), &err), HL_ERR_SYNTAX);
  assert_non_null(strstr(err.msg, "f.osim:1: malformed XML"));
  assert_non_null(strstr(err.msg, "UTF-8"));
}

static void test_osim_deep_nesting_and_huge_attribute(void **state) {
  (void)state;
  HlError err;
  Buf b = {0};
  put(&b, "%s", HEAD);
  for (int i = 0; i < 20000; i++) put(&b, "<a>");
  for (int i = 0; i < 20000; i++) put(&b, "</a>");
  put(&b, "%s", TAIL);
  assert_int_equal(osim_mem(b.s, b.n, &err), HL_ERR_SYNTAX); /* libxml2's depth limit */
  assert_non_null(strstr(err.msg, "depth"));
  b.n = 0;
  put(&b, "<OpenSimDocument Version=\"40000\"><Model name=\"");
  for (int i = 0; i < 200000; i++) put(&b, "xxxxx");
  put(&b, "\"><Ground name=\"ground\"/>%s", TAIL);
  assert_int_equal(osim_mem(b.s, b.n, &err), HL_OK); /* a 1 MB name is only a long name */
  free(b.s);
}

static void test_osim_entities_are_not_expanded(void **state) {
  (void)state;
  HlError err;
  const char *xxe = "<?xml version=\"1.0\"?><!DOCTYPE l [<!ENTITY x SYSTEM \"file:///etc/passwd\">]>"
                    "<OpenSimDocument Version=\"40000\"><Model name=\"&x;\"><Ground name=\"ground\"/>" TAIL;
  assert_int_equal(osim_mem(xxe, strlen(xxe), &err), HL_ERR_SYNTAX);
  Buf b = {0};
  put(&b, "<?xml version=\"1.0\"?><!DOCTYPE l [<!ENTITY a0 \"aaaaaaaaaa\">");
  for (int i = 1; i < 8; i++) {
    put(&b, "<!ENTITY a%d \"", i);
    for (int k = 0; k < 10; k++) put(&b, "&a%d;", i - 1);
    put(&b, "\">");
  }
  put(&b, "]><OpenSimDocument Version=\"40000\"><Model name=\"&a7;\"><Ground name=\"ground\"/>%s", TAIL);
  assert_int_equal(osim_mem(b.s, b.n, &err), HL_ERR_SYNTAX); /* 10^8 bytes refused, not built */
  free(b.s);
}

static void test_osim_nan_inf_numbers(void **state) {
  (void)state;
  HlError err;
  const char *nan_mass = HEAD "<BodySet><objects><Body name=\"b\"><mass>nan</mass></Body></objects></BodySet>" TAIL;
  assert_int_equal(osim_mem(nan_mass, strlen(nan_mass), &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "f.osim:1: <mass> of <Body name=\"b\">: must hold finite numbers, found 'nan'"));
  const char *inf_com = HEAD "<BodySet><objects><Body name=\"b\"><mass>1</mass><mass_center>inf 0 0</mass_center>"
                        "</Body></objects></BodySet>" TAIL;
  assert_true(osim_mem(inf_com, strlen(inf_com), &err) < 0);
  assert_non_null(strstr(err.msg, "f.osim:1:"));
  /* NaN and Inf were read into frames, mass centres, inertias, coordinate defaults and ranges
   * and went on into the model as NaN (fixed in osim_xml.c / osim.c); OpenSim's "Inf" control
   * limits stay readable. */
  static const char *const bad[] = {
    "<mass_center>inf 0 0</mass_center>", "<inertia>nan 1 1 0 0 0</inertia>",
    "<inertia_xx>nan</inertia_xx>"};
  static const char *const badq[] = {"<range>nan 1</range>", "<default_value>inf</default_value>"};
  char x[2048];
  for (size_t i = 0; i < 5; i++) {
    snprintf(x, sizeof x,
             HEAD "<BodySet><objects><Body name=\"b\"><mass>1</mass>%s</Body></objects></BodySet>"
             "<JointSet><objects><PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
             "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\">%s"
             "</Coordinate></coordinates><frames><PhysicalOffsetFrame name=\"o\"><socket_parent>/ground"
             "</socket_parent><translation>%s</translation></PhysicalOffsetFrame></frames></PinJoint>"
             "</objects></JointSet>" TAIL,
             i < 3 ? bad[i] : "", i == 3 || i == 4 ? badq[i - 3] : "", i == 4 ? "0 0 0" : "0 0 0");
    int st = osim_mem(x, strlen(x), &err);
    if (st != HL_ERR_INPUT) fail_msg("case %zu: status %d (%s)", i, st, err.msg);
    assert_non_null(strstr(err.msg, "finite"));
  }
  snprintf(x, sizeof x,
           HEAD "<BodySet><objects><Body name=\"b\"><mass>1</mass></Body></objects></BodySet>"
           "<JointSet><objects><PinJoint name=\"j\"><socket_parent_frame>o</socket_parent_frame>"
           "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\"/>"
           "</coordinates><frames><PhysicalOffsetFrame name=\"o\"><socket_parent>/ground</socket_parent>"
           "<translation>nan 0 0</translation></PhysicalOffsetFrame></frames></PinJoint></objects></JointSet>" TAIL);
  assert_int_equal(osim_mem(x, strlen(x), &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "<translation> of"));
  snprintf(x, sizeof x,
           HEAD "<BodySet><objects><Body name=\"b\"><mass>1</mass></Body></objects></BodySet>"
           "<JointSet><objects><PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
           "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\"/>"
           "</coordinates></PinJoint></objects></JointSet><ForceSet><objects><CoordinateActuator name=\"a\">"
           "<coordinate>q</coordinate><optimal_force>1</optimal_force><min_control>-Inf</min_control>"
           "<max_control>Inf</max_control></CoordinateActuator></objects></ForceSet>" TAIL);
  if (osim_mem(x, strlen(x), &err) != HL_OK) fail_msg("%s", err.msg);
  /* a PathWrap range of 1e10 was cast to int (undefined behaviour); now refused */
  for (int bad_range = 0; bad_range < 2; bad_range++) {
    snprintf(x, sizeof x,
             HEAD "<BodySet><objects><Body name=\"b\"><mass>1</mass><WrapObjectSet><objects>"
             "<WrapCylinder name=\"cyl\"><radius>0.05</radius><length>1</length></WrapCylinder>"
             "</objects></WrapObjectSet></Body></objects></BodySet>"
             "<JointSet><objects><PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
             "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\"/>"
             "</coordinates></PinJoint></objects></JointSet>"
             "<ForceSet><objects><Thelen2003Muscle name=\"mu\"><GeometryPath><PathPointSet><objects>"
             "<PathPoint name=\"p1\"><socket_parent_frame>/ground</socket_parent_frame><location>0 1 0</location></PathPoint>"
             "<PathPoint name=\"p2\"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0.1 0 0</location></PathPoint>"
             "</objects></PathPointSet><PathWrapSet><objects><PathWrap><wrap_object>cyl</wrap_object>"
             "<range>%s</range></PathWrap></objects></PathWrapSet></GeometryPath></Thelen2003Muscle></objects></ForceSet>" TAIL,
             bad_range ? "1e10 2" : "-1 -1");
    int st = osim_mem(x, strlen(x), &err);
    if (bad_range) {
      assert_int_equal(st, HL_ERR_INPUT);
      assert_non_null(strstr(err.msg, "path point indices"));
    } else if (st != HL_OK) {
      fail_msg("%s", err.msg);
    }
  }
}

/* A 400-body chain: read, tree built (no recursion limit, no quadratic blow-up worth a test
 * timeout). */
static void test_osim_long_chain(void **state) {
  (void)state;
  enum { N = 400 };
  Buf b = {0};
  put(&b, "%s<BodySet><objects>", HEAD);
  for (int i = 0; i < N; i++) put(&b, "<Body name=\"b%d\"><mass>1</mass></Body>", i);
  put(&b, "</objects></BodySet><JointSet><objects>");
  for (int i = 0; i < N; i++) {
    char parent[32];
    if (i == 0) snprintf(parent, sizeof parent, "/ground");
    else snprintf(parent, sizeof parent, "/bodyset/b%d", i - 1);
    put(&b, "<PinJoint name=\"j%d\"><socket_parent_frame>%s</socket_parent_frame><socket_child_frame>"
            "/bodyset/b%d</socket_child_frame><coordinates><Coordinate name=\"q%d\"/></coordinates></PinJoint>",
        i, parent, i, i);
  }
  put(&b, "</objects></JointSet>%s", TAIL);
  OsimModel *m = NULL;
  HlError err;
  assert_int_equal(osim_read_memory(b.s, b.n, "chain.osim", &m, &err), HL_OK);
  assert_int_equal(m->ncoords, N);
  ModelTree *t = NULL;
  HlError me;
  assert_int_equal(model_tree_new(m, &t, &me), 0);
  model_tree_free(t);
  osim_free(m);
  free(b.s);
}

/* ---- tables ----------------------------------------------------------------------------- */
static void test_table_empty_and_header_only(void **state) {
  (void)state;
  DataTable *t;
  HlError err;
  assert_int_equal(table_mem("e.mot", "", 0, &t, &err), HL_ERR_SYNTAX);
  assert_null(t);
  assert_non_null(strstr(err.msg, "e.mot:1"));
  assert_int_equal(table_mem("e.csv", "", 0, &t, &err) < 0, 1);
  const char *hdr = "x\nversion=1\nnRows=0\nnColumns=2\nendheader\ntime\ta\n";
  int st = table_mem("h.mot", hdr, strlen(hdr), &t, &err);
  if (st == 0) { /* an empty table is acceptable if it is consistent */
    assert_int_equal(t->nrows, 0);
    data_table_free(t);
  } else {
    assert_non_null(strstr(err.msg, "h.mot"));
  }
}

static void test_table_bom_and_invalid_utf8(void **state) {
  (void)state;
  DataTable *t;
  HlError err;
  const char *bom = "\xef\xbb\xbftime,a\n0,1\n1,2\n";
  assert_int_equal(table_mem("b.csv", bom, strlen(bom), &t, &err), 0);
  assert_int_equal(t->ncols, 1);
  assert_string_equal(t->names[0], "a");
  data_table_free(t);
  const char *utf = "time,\xff\xfe\xc3,\xe2\x82\n0,1,2\n1,2,3\n";
  if (table_mem("u.csv", utf, strlen(utf), &t, &err) == 0) {
    assert_int_equal(t->ncols, 2); /* labels are bytes; they need not be UTF-8 */
    data_table_free(t);
  }
  /* UTF-16 is not a supported encoding: an error naming the file, no crash */
  const char u16[] = "\xff\xfet\0i\0m\0e\0,\0a\0\n\0";
  assert_true(table_mem("w.csv", u16, sizeof u16 - 1, &t, &err) < 0);
  assert_non_null(strstr(err.msg, "w.csv"));
}

static void test_table_nan_inf(void **state) {
  (void)state;
  DataTable *t;
  HlError err;
  const char *nanv = "x\nversion=1\nnRows=2\nnColumns=2\nendheader\ntime\ta\n0\tnan\n1\t1\n";
  assert_int_equal(table_mem("n.mot", nanv, strlen(nanv), &t, &err), HL_ERR_SYNTAX);
  assert_non_null(strstr(err.msg, "n.mot:7:"));
  assert_non_null(strstr(err.msg, "non-finite"));
  const char *inft = "x\nversion=1\nnRows=2\nnColumns=2\nendheader\ntime\ta\n0\t1\ninf\t1\n";
  assert_int_equal(table_mem("i.mot", inft, strlen(inft), &t, &err), HL_ERR_SYNTAX);
  assert_non_null(strstr(err.msg, "i.mot:8:1"));
  const char *big = "time,a\n0,1e999\n1,2\n"; /* overflows to inf */
  assert_true(table_mem("o.csv", big, strlen(big), &t, &err) < 0);
  assert_non_null(strstr(err.msg, "o.csv:2"));
}

/* A header that claims 10^14 rows and 10^12 columns must not be believed for allocation. */
static void test_table_lying_header(void **state) {
  (void)state;
  DataTable *t;
  HlError err;
  const char *s = "x\nversion=1\nnRows=99999999999999\nnColumns=999999999999\nendheader\ntime\ta\n0\t1\n";
  int st = table_mem("l.mot", s, strlen(s), &t, &err);
  if (st == 0) {
    assert_int_equal(t->nrows, 1);
    assert_int_equal(t->ncols, 1);
    assert_true(t->nnotes > 0); /* the mismatch is reported */
    data_table_free(t);
  } else {
    assert_non_null(strstr(err.msg, "l.mot"));
  }
}

static void test_table_many_columns_and_rows(void **state) {
  (void)state;
  DataTable *t;
  HlError err;
  enum { NC = 20000, NR = 50000 };
  Buf b = {0};
  put(&b, "time");
  for (int c = 0; c < NC; c++) put(&b, ",c%d", c);
  put(&b, "\n0");
  for (int c = 0; c < NC; c++) put(&b, ",%d", c);
  put(&b, "\n1");
  for (int c = 0; c < NC; c++) put(&b, ",%d", -c);
  put(&b, "\n");
  assert_int_equal(table_mem("wide.csv", b.s, b.n, &t, &err), 0);
  assert_int_equal(t->ncols, NC);
  assert_true(data_table_col(t, NC - 1)[1] == -(double)(NC - 1));
  data_table_free(t);
  b.n = 0;
  put(&b, "time,a\n");
  for (int r = 0; r < NR; r++) put(&b, "%.4f,%d\n", r * 1e-3, r);
  assert_int_equal(table_mem("long.csv", b.s, b.n, &t, &err), 0);
  assert_int_equal(t->nrows, NR);
  assert_true(t->data[NR - 1] == NR - 1);
  data_table_free(t);
  /* one row too short deep inside: an error at that line */
  char *p = strstr(b.s, "\n40000.0000,"); /* absent: times are 40.0000 */
  assert_null(p);
  p = strstr(b.s, "\n40.0000,40000\n");
  assert_non_null(p);
  memcpy(p + 1, "40.0000 ", 8); /* the comma gone: one field */
  assert_true(table_mem("long.csv", b.s, b.n, &t, &err) < 0);
  assert_non_null(strstr(err.msg, "long.csv:40002"));
  free(b.s);
}

/* Found by fuzz_pipeline: NaN crop margins gave a NaN simulation window with status 0, and
 * negative ones a window that misses the analysed cycle (fixed in data_pipeline.c). */
static void test_crop_margins(void **state) {
  (void)state;
  double td[3] = {1.0, 2.0, 3.0};
  DataEvents ev = {.ntd = 3, .nto = 0, .td = td, .to = NULL};
  double t0, t1, a0, a1;
  DataCrop c = data_crop_td_to_td(0.15, 0.15);
  assert_int_equal(data_crop_window(&c, &ev, 0.0, 4.0, &t0, &t1, &a0, &a1), 0);
  assert_true(fabs(t0 - 0.85) < 1e-12 && a0 == 1.0 && a1 == 2.0 && fabs(t1 - 2.15) < 1e-12);
  const double bad[] = {NAN, -0.1, INFINITY};
  for (int i = 0; i < 3; i++) {
    c = data_crop_td_to_td(bad[i], 0.15);
    assert_int_equal(data_crop_window(&c, &ev, 0.0, 4.0, &t0, &t1, &a0, &a1), HL_ERR_INPUT);
    c = data_crop_td_to_td(0.15, bad[i]);
    assert_int_equal(data_crop_window(&c, &ev, 0.0, 4.0, &t0, &t1, &a0, &a1), HL_ERR_INPUT);
  }
}

/* ---- ExternalLoads ----------------------------------------------------------------------- */
static void test_loads_hostile(void **state) {
  (void)state;
  OsimExternalLoads *l = NULL;
  HlError err;
  assert_int_equal(osim_loads_read_memory("", 0, "l.xml", &l, &err), HL_ERR_SYNTAX);
  assert_null(l);
  assert_non_null(strstr(err.msg, "l.xml:"));
  Buf b = {0};
  put(&b, "<OpenSimDocument><ExternalLoads name=\"l\">");
  for (int i = 0; i < 5000; i++) put(&b, "<objects>");
  for (int i = 0; i < 5000; i++) put(&b, "</objects>");
  put(&b, "</ExternalLoads></OpenSimDocument>");
  assert_int_equal(osim_loads_read_memory(b.s, b.n, "l.xml", &l, &err), HL_ERR_SYNTAX);
  assert_null(l);
  const char *nan_cut = "<OpenSimDocument><ExternalLoads name=\"l\"><objects/><datafile>g.mot</datafile>"
                        "<lowpass_cutoff_frequency_for_load_kinematics>nan"
                        "</lowpass_cutoff_frequency_for_load_kinematics></ExternalLoads></OpenSimDocument>";
  /* a NaN cut-off was accepted (fixed for every number in osim_xml.c) */
  assert_int_equal(osim_loads_read_memory(nan_cut, strlen(nan_cut), "l.xml", &l, &err), HL_ERR_INPUT);
  assert_null(l);
  assert_non_null(strstr(err.msg, "l.xml:1:"));
  assert_non_null(strstr(err.msg, "must hold finite numbers"));
  free(b.s);
}

/* ---- surrogate cache ---------------------------------------------------------------------- */
static void test_cache_hostile(void **state) {
  (void)state;
  const char *x = HEAD "<BodySet><objects><Body name=\"b\"><mass>1</mass></Body></objects></BodySet>"
                  "<JointSet><objects><PinJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
                  "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\"/>"
                  "</coordinates></PinJoint></objects></JointSet>"
                  "<ForceSet><objects><Thelen2003Muscle name=\"mu\"><GeometryPath><PathPointSet><objects>"
                  "<PathPoint name=\"p1\"><socket_parent_frame>/ground</socket_parent_frame><location>0 1 0</location></PathPoint>"
                  "<PathPoint name=\"p2\"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0.1 0 0</location></PathPoint>"
                  "</objects></PathPointSet></GeometryPath></Thelen2003Muscle></objects></ForceSet>" TAIL;
  OsimModel *m = NULL;
  HlError err;
  assert_int_equal(osim_read_memory(x, strlen(x), "c.osim", &m, &err), HL_OK);
  char path[] = "/tmp/hypoload_fuzzio_cache_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  PathSurrogate s[1];
  HlError he = {0};
  static const struct { const char *text; int want; const char *where; } cases[] = {
    {"", HL_ERR_SYNTAX, ":1: malformed"},
    {"\xef\xbb\xbfhypoload-surrogates 1 key 1 n 1\n", HL_ERR_SYNTAX, ":1: malformed"},
    {"hypoload-surrogates 1 key 1 n 1\n", HL_ERR_SYNTAX, ":2: malformed"},
    {"hypoload-surrogates 1 key 2 n 1\nmu 0\n", 1, NULL},  /* another key: refit */
    {"hypoload-surrogates 1 key 1 n 1\nmu 5\n", HL_ERR_SYNTAX, ":2: malformed"},
    {"hypoload-surrogates 1 key 1 n 1\nmu 1 q 99 0 1 0 1 0 0 0 0 0\n", HL_ERR_SYNTAX, ":2: malformed"},
    {"hypoload-surrogates 1 key 1 n 1\nmu 1 q 1 0 1 0 1 0 0 0 0 2 nan 1\n", HL_ERR_SYNTAX, ":2: malformed"},
    {"hypoload-surrogates 1 key 1 n 1\nmu 1 q 1 0 1 0 1 0 0 0 0 2 inf 1\n", HL_ERR_SYNTAX, ":2: malformed"},
    {"hypoload-surrogates 1 key 1 n 1\nmu 1 q 1 0 1 0 1 0 0 0 0 2 0.5 1\n", 0, NULL},
  };
  for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
    FILE *f = fopen(path, "wb");
    fputs(cases[i].text, f);
    fclose(f);
    int st = path_surrogates_load(path, 1, m, 1, s, &he);
    if (st != cases[i].want) fail_msg("case %zu: status %d, expected %d (%s)", i, st, cases[i].want, he.msg);
    if (cases[i].where) assert_non_null(strstr(he.msg, cases[i].where));
  }
  assert_true(s[0].fit.coef[0] == 0.5 && s[0].fit.coef[1] == 1.0);
  unlink(path);
  osim_free(m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_osim_empty_and_garbage),
    cmocka_unit_test(test_osim_bom_and_utf8),
    cmocka_unit_test(test_osim_deep_nesting_and_huge_attribute),
    cmocka_unit_test(test_osim_entities_are_not_expanded),
    cmocka_unit_test(test_osim_nan_inf_numbers),
    cmocka_unit_test(test_osim_long_chain),
    cmocka_unit_test(test_table_empty_and_header_only),
    cmocka_unit_test(test_table_bom_and_invalid_utf8),
    cmocka_unit_test(test_table_nan_inf),
    cmocka_unit_test(test_table_lying_header),
    cmocka_unit_test(test_table_many_columns_and_rows),
    cmocka_unit_test(test_crop_margins),
    cmocka_unit_test(test_loads_hostile),
    cmocka_unit_test(test_cache_hostile),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
