/* test_synth.c: the synthetic participant's hop template (synth.h) against closed-form answers:
 * the vertical GRF impulse per cycle carries the emulated body weight (level * m * g * T), the
 * half-sine peak is pi m g_eff T / (2 tc), the pelvis height is periodic and its stance excursion
 * equals the spring-mass integral, the foot stays flat with the heel sphere fixed through
 * stance (checked on the model's own forward kinematics), the support column is (1 - level) BW;
 * bad inputs give errors, not crashes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/model.h"
#include "hypoload/synth.h"

#define MODEL_FILE "stdlib/models/hopper2d.osim"

static OsimModel *load(void) {
  OsimModel *m = NULL;
  OsimErr e;
  assert_int_equal(osim_read_file(MODEL_FILE, &m, &e), 0);
  return m;
}

static long col(const DataTable *t, const char *n) {
  long c = data_table_find(t, n);
  assert_true(c >= 0);
  return c;
}

/* heel and toe sphere positions at row r of the template */
static void foot_at(const OsimModel *m, const DataTable *K, size_t r, double heel[3], double toe[3]) {
  ModelTree *tr = NULL;
  ModelErr me;
  assert_int_equal(model_tree_new(m, &tr, &me), 0);
  int bodies[2];
  double pts[6];
  int found = 0;
  for (int i = 0; i < m->nmarkers; i++) {
    int k = !strcmp(m->markers[i].name, "contact_sphere1_r") ? 0 : !strcmp(m->markers[i].name, "contact_sphere2_r") ? 1 : -1;
    if (k < 0) continue;
    bodies[k] = m->markers[i].body;
    memcpy(pts + 3 * k, m->markers[i].location, sizeof(double) * 3);
    found++;
  }
  assert_int_equal(found, 2);
  SxFunc *f = model_station_func_new(tr, 2, bodies, pts, &me);
  assert_non_null(f);
  double q[16], pos[6], w[4096];
  assert_true(sx_func_work(f) <= 4096);
  for (int c = 0; c < m->ncoords; c++) q[c] = data_table_col(K, (size_t)c)[r];
  const double *in[3] = {q, NULL, NULL};
  double *out[3] = {NULL, NULL, NULL};
  out[sx_func_out_index(f, "pos")] = pos;
  for (int i = 0; i < sx_func_n_in(f); i++) in[i] = strcmp(sx_func_in_name(f, i), "q") ? NULL : q;
  sx_func_eval(f, in, out, w);
  memcpy(heel, pos, sizeof(double) * 3);
  memcpy(toe, pos + 3, sizeof(double) * 3);
  sx_func_free(f);
  model_tree_free(tr);
}

static void check_level(double level, double freq, double tc) {
  OsimModel *m = load();
  SynthHop h;
  synth_hop_defaults(&h);
  h.level = level, h.freq = freq, h.contact = tc, h.dt = 0.001;
  h.td0 = 0.1, h.duration = 0.1 + 2 / freq;
  DataTable *K = NULL, *G = NULL;
  char err[256];
  assert_int_equal(synth_template(m, &h, &K, &G, err, sizeof err), 0);
  double T = 1 / freq, ge = level * 9.81, bw = h.mass * 9.81;
  const double *fy = data_table_col(G, (size_t)col(G, "ground_force_vy"));
  const double *sup = data_table_col(G, (size_t)col(G, "bwss_force_vy"));
  const double *ty = data_table_col(K, (size_t)col(K, "pelvis_ty"));
  /* impulse over one cycle [td0, td0 + T] (trapezoid) and peak */
  double imp = 0, pk = 0;
  for (size_t r = 0; r + 1 < K->nrows; r++) {
    if (G->time[r] < h.td0 - 1e-9 || G->time[r + 1] > h.td0 + T + 1e-9) continue;
    imp += 0.5 * (fy[r] + fy[r + 1]) * (G->time[r + 1] - G->time[r]);
    pk = fmax(pk, fy[r]);
  }
  assert_true(fabs(imp - level * bw * T) < 2e-3 * level * bw * T);
  assert_true(fabs(pk - M_PI * h.mass * ge * T / (2 * tc)) < 1e-3 * pk);
  assert_true(fabs(sup[0] - (1 - level) * bw) < 1e-9);
  /* periodic pelvis height; minimum at mid-stance = spring-mass excursion */
  double v0 = ge * (T - tc) / 2;
  size_t r0 = (size_t)llround(h.td0 / h.dt), r1 = (size_t)llround((h.td0 + T) / h.dt), rm = (size_t)llround((h.td0 + tc / 2) / h.dt);
  assert_true(fabs(ty[r0] - ty[r1]) < v0 * h.dt + 1e-9); /* r1 is T rounded to the sample step */
  double w = M_PI / tc, fpk = M_PI * h.mass * ge * T / (2 * tc), c = tc / 2;
  double dy = -v0 * c + fpk / h.mass / w * (c - sin(w * c) / w) - ge * c * c / 2;
  assert_true(fabs(ty[rm] - ty[r0] - dy) < 1e-4); /* mid-stance rounded to the sample step */
  assert_true(dy < 0);
  /* stance: heel fixed, foot flat (heel and toe at the same height as standing) */
  double h0[3], t0[3], h1[3], t1[3];
  foot_at(m, K, r0, h0, t0);
  foot_at(m, K, rm, h1, t1);
  assert_true(fabs(h1[0] - h0[0]) < 1e-6 && fabs(h1[1] - h0[1]) < 1e-6);
  assert_true(fabs((t1[1] - h1[1]) - (t0[1] - h0[1])) < 1e-6);
  /* flight: the foot is off the ground at mid-flight */
  size_t rf = (size_t)llround((h.td0 + tc + (T - tc) / 2) / h.dt);
  foot_at(m, K, rf, h1, t1);
  assert_true(h1[1] > h0[1] + 0.005 && t1[1] > t0[1] + 0.005);
  assert_true(fy[rf] == 0);
  data_table_free(K);
  data_table_free(G);
  osim_free(m);
}

static void test_moon(void **st) {
  (void)st;
  check_level(0.17, 1.88, 0.29);
}

static void test_earth(void **st) {
  (void)st;
  check_level(1.0, 1.85, 0.34);
}

static void test_half(void **st) {
  (void)st;
  check_level(0.5, 2.16, 0.32);
}

static void test_bad_inputs(void **st) {
  (void)st;
  OsimModel *m = load();
  SynthHop h;
  synth_hop_defaults(&h);
  h.duration = 1;
  DataTable *K = NULL, *G = NULL;
  char err[256] = "";
  h.contact = 0.6; /* longer than the cycle */
  assert_true(synth_template(m, &h, &K, &G, err, sizeof err) < 0);
  assert_non_null(strstr(err, "contact time"));
  assert_null(K);
  synth_hop_defaults(&h);
  h.duration = 1, h.level = 0;
  assert_true(synth_template(m, &h, &K, &G, err, sizeof err) < 0);
  assert_non_null(strstr(err, "gravity level"));
  synth_hop_defaults(&h);
  h.duration = 1, h.freq = NAN;
  assert_true(synth_template(m, &h, &K, &G, err, sizeof err) < 0);
  synth_hop_defaults(&h);
  h.duration = 1, h.crouch = NAN;
  assert_true(synth_template(m, &h, &K, &G, err, sizeof err) < 0);
  osim_free(m);
  /* a model without the heel marker */
  static const char doc[] =
      "<OpenSimDocument Version=\"40000\"><Model name=\"x\"><BodySet><objects>"
      "<Body name=\"b\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>"
      "</objects></BodySet></Model></OpenSimDocument>";
  OsimErr oe;
  if (osim_read_memory(doc, sizeof doc - 1, "tiny.osim", &m, &oe) == 0) {
    synth_hop_defaults(&h);
    h.duration = 1;
    assert_true(synth_template(m, &h, &K, &G, err, sizeof err) < 0);
    osim_free(m);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_moon),
      cmocka_unit_test(test_earth),
      cmocka_unit_test(test_half),
      cmocka_unit_test(test_bad_inputs),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
