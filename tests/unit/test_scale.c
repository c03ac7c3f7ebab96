/* test_scale.c: scale factors, the scaled model, the ScaleTool setup reader and the .osim writer;
 * against OpenSim's ScaleTool outputs of oracle case 09 when the oracle is present. */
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
#include "hypoload/fs.h"
#include "hypoload/osim.h"
#include "hypoload/osim_scale.h"
#include "hypoload/osim_write.h"
#include "hypoload/path.h"
#include "hypoload/scale.h"

#define HOPPER "stdlib/models/hopper2d.osim"
#define CASE "09_gait2354_scale_ik/"

static char *slurp(const char *path, size_t *len) {
  char *buf = NULL;
  HlError e;
  if (fs_read_file(path, &(FsReadOpts){FS_MAX_MODEL_BYTES, false}, &buf, len, &e) != HL_OK) fail_msg("%s", e.msg);
  return buf;
}

static OsimModel *parse(const char *text, size_t len, const char *name) {
  OsimModel *m = NULL;
  HlError e;
  if (osim_read_memory(text, len, name, &m, &e) != HL_OK) fail_msg("%s", e.msg);
  return m;
}

/* |a - b| <= tol * max(1, |b|) */
static void near(double a, double b, double tol, const char *what, const char *name) {
  if (!(fabs(a - b) <= tol * fmax(1.0, fabs(b)))) fail_msg("%s %s: %.17g, expected %.17g", what, name, a, b);
}
static void near_rel(double a, double b, double tol, const char *what, const char *name) {
  if (!(fabs(a - b) <= tol * fmax(1e-3, fabs(b)))) fail_msg("%s %s: %.17g, expected %.17g", what, name, a, b);
}

static void same_fn(const OsimFunction *a, const OsimFunction *b, const char *name) {
  if (!a || !b) {
    if (a != b) fail_msg("function of %s: present in one model only", name);
    return;
  }
  for (double x = -2; x <= 2; x += 0.25) {
    double va = osim_function_eval(a, x, NULL, NULL), vb = osim_function_eval(b, x, NULL, NULL);
    near(va, vb, 1e-14, "function", name);
  }
}

/* Every value the writer writes, equal in a and b (tol relative). */
static void same_model(const OsimModel *a, const OsimModel *b, double tol) {
  assert_int_equal(a->nbodies, b->nbodies);
  assert_int_equal(a->njoints, b->njoints);
  assert_int_equal(a->nmarkers, b->nmarkers);
  assert_int_equal(a->nmuscles, b->nmuscles);
  assert_int_equal(a->npoints, b->npoints);
  assert_int_equal(a->nwraps, b->nwraps);
  for (int i = 0; i < a->nbodies; i++) {
    near(a->bodies[i].mass, b->bodies[i].mass, tol, "mass", a->bodies[i].name);
    for (int k = 0; k < 3; k++) near(a->bodies[i].com[k], b->bodies[i].com[k], tol, "com", a->bodies[i].name);
    for (int k = 0; k < 6; k++) near(a->bodies[i].inertia[k], b->bodies[i].inertia[k], tol, "inertia", a->bodies[i].name);
  }
  for (int j = 0; j < a->njoints; j++) {
    const OsimJoint *x = &a->joints[j], *y = &b->joints[j];
    for (int k = 0; k < 3; k++) {
      near(x->in_parent.p[k], y->in_parent.p[k], tol, "joint parent frame", x->name);
      near(x->in_child.p[k], y->in_child.p[k], tol, "joint child frame", x->name);
      near(x->in_parent.r[k], y->in_parent.r[k], tol, "joint parent orientation", x->name);
    }
    for (int k = 0; k < 6; k++) same_fn(x->axes[k].fn, y->axes[k].fn, x->name);
  }
  for (int i = 0; i < a->nmarkers; i++)
    for (int k = 0; k < 3; k++) near(a->markers[i].location[k], b->markers[i].location[k], tol, "marker", a->markers[i].name);
  for (int i = 0; i < a->npoints; i++) {
    for (int k = 0; k < 3; k++) near(a->points[i].location[k], b->points[i].location[k], tol, "path point", a->points[i].name);
    for (int k = 0; k < 3; k++) same_fn(a->points[i].moving_fn[k], b->points[i].moving_fn[k], a->points[i].name);
  }
  for (int i = 0; i < a->nmuscles; i++) {
    near(a->muscles[i].optimal_fiber_length, b->muscles[i].optimal_fiber_length, tol, "l_opt", a->muscles[i].name);
    near(a->muscles[i].tendon_slack_length, b->muscles[i].tendon_slack_length, tol, "l_ts", a->muscles[i].name);
  }
  for (int i = 0; i < a->nwraps; i++) {
    for (int k = 0; k < 3; k++) near(a->wraps[i].translation[k], b->wraps[i].translation[k], tol, "wrap", a->wraps[i].name);
    if (!isnan(b->wraps[i].radius)) near(a->wraps[i].radius, b->wraps[i].radius, tol, "wrap radius", a->wraps[i].name);
    if (!isnan(b->wraps[i].length)) near(a->wraps[i].length, b->wraps[i].length, tol, "wrap length", a->wraps[i].name);
  }
}

/* A setup with manual factors only (no file). */
static OsimScaleSetup *manual_setup(int n, OsimScale *scales) {
  OsimScaleSetup *s = calloc(1, sizeof *s);
  assert_non_null(s);
  arena_init(&s->arena);
  s->file = "test";
  s->norder = 1;
  s->order[0] = OSIM_SCALE_MANUAL;
  s->nscales = n;
  s->scales = scales;
  s->time_range[0] = -INFINITY;
  s->time_range[1] = INFINITY;
  return s;
}
static void manual_free(OsimScaleSetup *s) {
  arena_free(&s->arena);
  free(s);
}

/* ---- without the oracle: the bundled hopper ------------------------------------------ */

/* Manual factors move what OpenSim moves: checked element by element against the generic model. */
static void test_manual_factors_scale_the_hopper(void **state) {
  (void)state;
  size_t len;
  char *text = slurp(HOPPER, &len);
  OsimModel *g = parse(text, len, HOPPER), *m = parse(text, len, HOPPER);
  OsimScale sc[2] = {{.segment = "tibia_r", .s = {1.1, 1.2, 0.9}, .apply = true},
                     {.segment = "femur_r", .s = {1.05, 1.05, 1.05}, .apply = true}};
  OsimScaleSetup *su = manual_setup(2, sc);
  ScaleResult *r = NULL;
  HlError e;
  assert_int_equal(scale_compute(m, su, NULL, &r, &e), HL_OK);
  int tib = osim_find_body(m, "tibia_r"), fem = osim_find_body(m, "femur_r");
  assert_true(r->s[3 * tib + 1] == 1.2 && r->s[3 * fem] == 1.05 && r->s[3 * osim_find_body(m, "pelvis")] == 1);
  ScaleOptions opt = {.preserve_mass_distribution = true, .mass = 80};
  assert_int_equal(scale_model(m, r, &opt, &e), HL_OK);
  near(osim_total_mass(m), 80, 1e-12, "total mass", "");
  double f = 80 / osim_total_mass(g);
  for (int b = 1; b < m->nbodies; b++) {
    near(m->bodies[b].mass, g->bodies[b].mass * f, 1e-12, "mass", m->bodies[b].name);
    for (int k = 0; k < 3; k++) {
      near(m->bodies[b].com[k], g->bodies[b].com[k] * r->s[3 * b + k], 1e-12, "com", m->bodies[b].name);
      near(m->bodies[b].inertia[k], g->bodies[b].inertia[k] * f, 1e-12, "inertia", m->bodies[b].name);
    }
  }
  for (int j = 0; j < m->njoints; j++)
    for (int k = 0; k < 3; k++) {
      near(m->joints[j].in_parent.p[k], g->joints[j].in_parent.p[k] * r->s[3 * m->joints[j].parent + k], 1e-12, "parent frame", m->joints[j].name);
      near(m->joints[j].in_child.p[k], g->joints[j].in_child.p[k] * r->s[3 * m->joints[j].child + k], 1e-12, "child frame", m->joints[j].name);
    }
  /* the knee's translation functions carry the femur's factor */
  int knee = osim_find_joint(m, "knee_r"), moved = 0;
  for (int k = 3; k < 6; k++) {
    const OsimFunction *fa = m->joints[knee].axes[k].fn, *fb = g->joints[knee].axes[k].fn;
    if (!fb || (fb->kind == OSIM_FN_LINEAR && fb->coef[0] == 1 && fb->coef[1] == 0)) continue;
    assert_int_equal(fa->kind, OSIM_FN_MULTIPLIER);
    near(osim_function_eval(fa, 0.3, NULL, NULL), 1.05 * osim_function_eval(fb, 0.3, NULL, NULL), 1e-14, "knee", "translation");
    moved++;
  }
  assert_true(moved > 0);
  for (int i = 0; i < m->nmarkers; i++)
    for (int k = 0; k < 3; k++)
      near(m->markers[i].location[k], g->markers[i].location[k] * r->s[3 * m->markers[i].body + k], 1e-12, "marker", m->markers[i].name);
  int nmoving = 0;
  for (int i = 0; i < m->npoints; i++) {
    const OsimPathPoint *p = &m->points[i], *q = &g->points[i];
    if (p->kind != OSIM_POINT_MOVING) {
      for (int k = 0; k < 3; k++) near(p->location[k], q->location[k] * r->s[3 * p->body + k], 1e-12, "point", p->name);
      continue;
    }
    for (int k = 0; k < 3; k++)
      if (q->moving_fn[k])
        near(osim_function_eval(p->moving_fn[k], 0.5, NULL, NULL), r->s[3 * p->body + k] * osim_function_eval(q->moving_fn[k], 0.5, NULL, NULL), 1e-14, "moving point", p->name), nmoving++;
  }
  assert_true(nmoving > 0);
  /* fibre and tendon lengths follow the default-pose path length */
  int changed = 0;
  for (int i = 0; i < m->nmuscles; i++) {
    double k = r->length_ratio[i];
    near(m->muscles[i].optimal_fiber_length, g->muscles[i].optimal_fiber_length * k, 1e-14, "l_opt", m->muscles[i].name);
    near(m->muscles[i].tendon_slack_length, g->muscles[i].tendon_slack_length * k, 1e-14, "l_ts", m->muscles[i].name);
    changed += fabs(k - 1) > 1e-3;
  }
  assert_true(changed > 0);
  scale_result_free(r);
  manual_free(su);
  osim_free(m);
  osim_free(g);
  hl_free(text);
}

/* Without preserve_mass_distribution: masses by sx sy sz first, then all to the subject's mass;
 * non-uniform factors re-derive the inertia of a cylinder (OpenSim's rule). */
static void test_masses_by_volume_and_cylinder_inertia(void **state) {
  (void)state;
  size_t len;
  char *text = slurp(HOPPER, &len);
  OsimModel *g = parse(text, len, HOPPER), *m = parse(text, len, HOPPER);
  OsimScale sc[1] = {{.segment = "tibia_r", .s = {1.1, 1.2, 0.9}, .apply = true}};
  OsimScaleSetup *su = manual_setup(1, sc);
  ScaleResult *r = NULL;
  HlError e;
  assert_int_equal(scale_compute(m, su, NULL, &r, &e), HL_OK);
  ScaleOptions opt = {.preserve_mass_distribution = false, .mass = -1};
  assert_int_equal(scale_model(m, r, &opt, &e), HL_OK);
  int t = osim_find_body(m, "tibia_r");
  near(m->bodies[t].mass, g->bodies[t].mass * 1.1 * 1.2 * 0.9, 1e-12, "mass", "tibia_r");
  near(osim_total_mass(m), osim_total_mass(g) + g->bodies[t].mass * (1.1 * 1.2 * 0.9 - 1), 1e-12, "total", "");
  /* tibia: least inertia about y (the cylinder's axis): I_yy = m r^2 / 2 with r^2 scaled by sx sz */
  double m0 = g->bodies[t].mass, m1 = m->bodies[t].mass, *I0 = g->bodies[t].inertia;
  double r2 = 2 * I0[1] / m0, L2 = 12 * (I0[0] - 0.25 * m0 * r2) / m0;
  near(m->bodies[t].inertia[1], 0.5 * m1 * r2 * 1.1 * 0.9, 1e-12, "I_yy", "tibia_r");
  near(m->bodies[t].inertia[0], m1 * (L2 * 1.44 / 12 + 0.25 * r2 * 0.99), 1e-12, "I_xx", "tibia_r");
  scale_result_free(r);
  manual_free(su);
  osim_free(m);
  osim_free(g);
  hl_free(text);
}

/* The written model reads back as the scaled model, and an unchanged model is written verbatim
 * but for the XML declaration's and empty elements' spelling. */
static void test_written_model_reads_back(void **state) {
  (void)state;
  size_t len;
  char *text = slurp(HOPPER, &len);
  OsimModel *m = parse(text, len, HOPPER);
  char *out = NULL;
  size_t olen = 0;
  HlError e;
  assert_int_equal(osim_write_memory(m, text, len, NULL, &out, &olen, &e), HL_OK);
  OsimModel *back = parse(out, olen, "written.osim");
  same_model(back, m, 0);
  osim_free(back);
  hl_free(out);
  OsimScale sc[2] = {{.segment = "calcn_r", .s = {1.3, 0.8, 1.1}, .apply = true},
                     {.segment = "femur_r", .s = {1.05, 1.05, 1.05}, .apply = true}};
  OsimScaleSetup *su = manual_setup(2, sc);
  ScaleResult *r = NULL;
  assert_int_equal(scale_compute(m, su, NULL, &r, &e), HL_OK);
  ScaleOptions opt = {.preserve_mass_distribution = true, .mass = 70};
  assert_int_equal(scale_model(m, r, &opt, &e), HL_OK);
  OsimWriteOptions wo = {.name = "subject", .frame_scale = r->s};
  assert_int_equal(osim_write_memory(m, text, len, &wo, &out, &olen, &e), HL_OK);
  back = parse(out, olen, "written.osim");
  assert_string_equal(back->name, "subject");
  same_model(back, m, 1e-15);
  /* written twice: the multiplier of a multiplier is updated, not nested */
  char *out2 = NULL;
  size_t olen2 = 0;
  assert_int_equal(scale_model(back, r, &opt, &e), HL_OK);
  assert_int_equal(osim_write_memory(back, out, olen, NULL, &out2, &olen2, &e), HL_OK);
  OsimModel *back2 = parse(out2, olen2, "written2.osim");
  same_model(back2, back, 1e-15);
  assert_null(strstr(out2, "<function><MultiplierFunction"));
  osim_free(back2);
  hl_free(out2);
  osim_free(back);
  hl_free(out);
  scale_result_free(r);
  manual_free(su);
  osim_free(m);
  hl_free(text);
}

/* A static trial made from the hopper's own markers stretched by 1.1: the measurement gives 1.1. */
static void test_measurement_from_a_trial(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError e;
  assert_int_equal(osim_read_file(HOPPER, &m, &e), HL_OK);
  PathModelFk *fk = NULL;
  assert_int_equal(path_model_fk_new(m, &fk, &e), HL_OK);
  double q[64];
  for (int c = 0; c < m->ncoords; c++) q[c] = m->coords[c].default_value;
  path_apply_couplers(m, q);
  PathFrame fr[32];
  assert_int_equal(path_model_fk(fk, q, fr), 0);
  char trc[4096];
  int at = snprintf(trc, sizeof trc, "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
                    "100\t100\t3\t3\tmm\t100\t1\t3\nFrame#\tTime\tA\t\t\tB\t\t\tC\n\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n");
  const char *names[2] = {"contact_sphere1_r", "contact_sphere2_r"};
  double g[2][3];
  for (int k = 0; k < 2; k++) {
    int i = 0;
    while (strcmp(m->markers[i].name, names[k])) i++;
    const PathFrame *f = &fr[m->markers[i].body];
    for (int a = 0; a < 3; a++)
      g[k][a] = f->p[a] + f->R[3 * a] * m->markers[i].location[0] + f->R[3 * a + 1] * m->markers[i].location[1] + f->R[3 * a + 2] * m->markers[i].location[2];
  }
  for (int row = 0; row < 3; row++) {
    at += snprintf(trc + at, sizeof trc - (size_t)at, "%d\t%.3f", row + 1, row * 0.01);
    for (int k = 0; k < 2; k++)
      for (int a = 0; a < 3; a++) at += snprintf(trc + at, sizeof trc - (size_t)at, "\t%.9f", 1100 * g[k][a] + 5 * a);
    at += snprintf(trc + at, sizeof trc - (size_t)at, "\t%.9f\t%.9f\t%.9f\n", 1.0, 1.0, 1.0);
  }
  DataTable *t = NULL;
  assert_int_equal(data_table_parse("t.trc", trc, strlen(trc), NULL, &t, &e), HL_OK);
  t->names[0] = "contact_sphere1_r_x", t->names[1] = "contact_sphere1_r_y", t->names[2] = "contact_sphere1_r_z";
  t->names[3] = "contact_sphere2_r_x", t->names[4] = "contact_sphere2_r_y", t->names[5] = "contact_sphere2_r_z";
  OsimMarkerPair pair = {names[0], names[1]};
  OsimBodyScale bs = {.body = "calcn_r", .axis = {true, false, true}};
  OsimMeasurement ms = {.name = "foot", .line = 7, .apply = true, .npairs = 1, .pairs = &pair, .nbodies = 1, .bodies = &bs};
  OsimScaleSetup *su = manual_setup(0, NULL);
  su->order[0] = OSIM_SCALE_MEASUREMENTS;
  su->nmeasurements = 1;
  su->measurements = &ms;
  ScaleResult *r = NULL;
  assert_int_equal(scale_compute(m, su, t, &r, &e), HL_OK);
  int c = osim_find_body(m, "calcn_r");
  near(r->s[3 * c], 1.1, 1e-9, "factor", "x");
  near(r->s[3 * c + 1], 1.0, 0, "factor", "y (not measured)");
  near(r->s[3 * c + 2], 1.1, 1e-9, "factor", "z");
  assert_int_equal(r->measured[0].nframes, 3);
  scale_result_free(r);
  /* a marker the trial lacks; coinciding markers; a gap in every frame */
  pair.b = "C";
  assert_int_equal(scale_compute(m, su, t, &r, &e), HL_ERR_REF);
  assert_non_null(strstr(e.msg, "'C' is not on the model"));
  pair.b = names[0];
  assert_int_equal(scale_compute(m, su, t, &r, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "coincide on the model"));
  pair.b = names[1];
  t->names[3] = "elsewhere_x";
  assert_int_equal(scale_compute(m, su, t, &r, &e), HL_ERR_REF);
  assert_non_null(strstr(e.msg, "is not in the static trial t.trc"));
  t->names[3] = "contact_sphere2_r_x";
  for (size_t i = 0; i < t->nrows; i++) data_table_col(t, 3)[i] = NAN;
  assert_int_equal(scale_compute(m, su, t, &r, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "no frame without a gap"));
  for (size_t i = 0; i < t->nrows; i++) data_table_col(t, 3)[i] = data_table_col(t, 0)[i];
  for (size_t i = 0; i < t->nrows; i++) data_table_col(t, 4)[i] = data_table_col(t, 1)[i];
  for (size_t i = 0; i < t->nrows; i++) data_table_col(t, 5)[i] = data_table_col(t, 2)[i];
  assert_int_equal(scale_compute(m, su, t, &r, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "coincide in the static trial"));
  su->measurements = NULL;
  su->nmeasurements = 0;
  manual_free(su);
  data_table_free(t);
  path_model_fk_free(fk);
  osim_free(m);
}

static void test_unknown_body_in_a_scale_set(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError e;
  assert_int_equal(osim_read_file(HOPPER, &m, &e), HL_OK);
  OsimScale sc[1] = {{.segment = "humerus_r", .line = 12, .s = {1, 1, 1}, .apply = true}};
  OsimScaleSetup *su = manual_setup(1, sc);
  ScaleResult *r = NULL;
  assert_int_equal(scale_compute(m, su, NULL, &r, &e), HL_ERR_REF);
  assert_string_equal(e.msg, "test:12: <Scale>: unknown body 'humerus_r' in the ScaleSet (not in " HOPPER ")");
  sc[0].apply = false; /* a Scale that does not apply is not looked at */
  assert_int_equal(scale_compute(m, su, NULL, &r, &e), HL_OK);
  scale_result_free(r);
  manual_free(su);
  osim_free(m);
}

static void test_setup_errors(void **state) {
  (void)state;
  OsimScaleSetup *s = NULL;
  HlError e;
  const char *bad_order = "<OpenSimDocument><ScaleTool name=\"x\"><ModelScaler><scaling_order> measurements sideways </scaling_order></ModelScaler></ScaleTool></OpenSimDocument>";
  assert_int_equal(osim_scale_setup_read_memory(bad_order, strlen(bad_order), "s.xml", &s, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "expected measurements or manualScale, found 'sideways'"));
  const char *bad_pair = "<OpenSimDocument><ScaleTool name=\"x\"><ModelScaler><MeasurementSet><objects><Measurement name=\"m\"><MarkerPairSet><objects><MarkerPair><markers> A </markers></MarkerPair></objects></MarkerPairSet></Measurement></objects></MeasurementSet></ModelScaler></ScaleTool></OpenSimDocument>";
  assert_int_equal(osim_scale_setup_read_memory(bad_pair, strlen(bad_pair), "s.xml", &s, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "s.xml:1: <markers> of <Measurement name=\"m\">: expected a <MarkerPair> with <markers> naming two markers"));
  const char *bad_scale = "<OpenSimDocument><ScaleTool name=\"x\"><ModelScaler><ScaleSet><objects><Scale><scales>1 -1 1</scales><segment>b</segment></Scale></objects></ScaleSet></ModelScaler></ScaleTool></OpenSimDocument>";
  assert_int_equal(osim_scale_setup_read_memory(bad_scale, strlen(bad_scale), "s.xml", &s, &e), HL_ERR_INPUT);
  assert_non_null(strstr(e.msg, "scale factors must be > 0"));
  const char *no_tool = "<OpenSimDocument><Model/></OpenSimDocument>";
  assert_int_equal(osim_scale_setup_read_memory(no_tool, strlen(no_tool), "s.xml", &s, &e), HL_ERR_INPUT);
  for (size_t k = 1; k < strlen(bad_scale); k += 7) { /* truncations never crash */
    if (osim_scale_setup_read_memory(bad_scale, k, "s.xml", &s, &e) == HL_OK) s = osim_scale_setup_free(s);
  }
  assert_int_equal(osim_scale_setup_read("/nonexistent/setup.xml", &s, &e), HL_ERR_IO);
}

/* Allocation k failing anywhere in the factors, the scaling and the writer: a clean
 * HL_ERR_NOMEM (ASan's leak check runs on exit), and success once k passes them all. */
static void test_allocation_failures_are_clean(void **state) {
  (void)state;
  size_t len;
  char *text = slurp(HOPPER, &len);
  OsimScale sc[1] = {{.segment = "tibia_r", .s = {1.1, 1.2, 0.9}, .apply = true}};
  OsimScaleSetup *su = manual_setup(1, sc);
  int ok = 0;
  for (long k = 1; k < 20000 && !ok; k += k < 200 ? 1 : 37) {
    OsimModel *m = parse(text, len, HOPPER);
    ScaleResult *r = NULL;
    char *out = NULL;
    size_t olen;
    HlError e;
    ScaleOptions opt = {.preserve_mass_distribution = false, .mass = 70};
    hl_alloc_fail_at(k);
    int st = scale_compute(m, su, NULL, &r, &e);
    if (st == HL_OK) st = scale_model(m, r, &opt, &e);
    if (st == HL_OK) st = osim_write_memory(m, text, len, NULL, &out, &olen, &e);
    hl_alloc_fail_at(0);
    if (st == HL_OK) ok = 1;
    else if (st != HL_ERR_NOMEM) fail_msg("allocation %ld: status %d (%s)", k, st, e.msg);
    hl_free(out);
    scale_result_free(r);
    osim_free(m);
  }
  assert_true(ok);
  manual_free(su);
  hl_free(text);
}

/* The whole run in memory (scale_subject): an empty setup filled like hypoload scale's flags,
 * manual factors, the subject's mass; the model written and read back; the static trial of the
 * mocap tests placing the markers with every model marker (empty IKTaskSet); allocation k
 * failing anywhere gives a clean HL_ERR_NOMEM. */
static void test_scale_subject_in_memory(void **state) {
  (void)state;
  OsimScaleSetup *su = scale_setup_new("flags");
  assert_non_null(su);
  assert_true(su->preserve_mass_distribution && su->scaler_apply && !su->placer_apply);
  su->model_file = "tests/mocap/hopper2d_markers.osim";
  su->scales = hl_calloc(1, sizeof *su->scales);
  su->scales[0] = (OsimScale){.segment = "femur_r", .s = {1.12, 1.12, 1.12}, .apply = true};
  su->nscales = 1;
  su->order[su->norder++] = OSIM_SCALE_MANUAL;
  su->mass = 70;
  ScaleSubject *sub = NULL;
  HlError e;
  assert_int_equal(scale_subject(su, &(ScaleSubjectOptions){.place = true}, &sub, &e), HL_OK);
  int fb = osim_find_body(sub->model, "femur_r");
  assert_true(fb > 0 && sub->res->s[3 * fb + 1] == 1.12 && sub->scaled && !sub->placed);
  assert_true(fabs(sub->res->mass_after - 70) < 1e-9);
  char *out = NULL;
  size_t olen;
  assert_int_equal(scale_subject_write_memory(sub, &out, &olen, &e), HL_OK);
  OsimModel *back = parse(out, olen, "back.osim");
  double total = 0;
  for (int b = 0; b < back->nbodies; b++) total += back->bodies[b].mass;
  assert_true(fabs(total - 70) < 1e-9);
  osim_free(back);
  hl_free(out);
  sub = scale_subject_free(sub);
  /* the markers placed on the static trial: every model marker, the truth's pose */
  su->placer_apply = true;
  su->marker_file = su->placer_marker_file = "tests/mocap/static_S01.trc";
  assert_int_equal(scale_subject(su, &(ScaleSubjectOptions){.place = true}, &sub, &e), HL_OK);
  assert_true(sub->placed && sub->placement.info.nmarkers == 12 && sub->placement.nmoved == 6);
  sub = scale_subject_free(sub);
  /* without the placement: the IK solver's own failures are test_ik's (some come back as
   * HL_ERR_INTERNAL with an out-of-memory message) */
  int ok = 0;
  for (long k = 1; k < 20000 && !ok; k += k < 300 ? 1 : 53) {
    hl_alloc_fail_at(k);
    int st = scale_subject(su, &(ScaleSubjectOptions){.place = false}, &sub, &e);
    hl_alloc_fail_at(0);
    if (st == HL_OK) ok = 1;
    else if (st != HL_ERR_NOMEM) fail_msg("allocation %ld: status %d (%s)", k, st, e.msg);
    sub = scale_subject_free(sub);
  }
  assert_true(ok);
  su->model_file = "/nonexistent/generic.osim";
  assert_int_equal(scale_subject(su, NULL, &sub, &e), HL_ERR_IO);
  assert_null(sub);
  assert_non_null(strstr(e.msg, "generic model: "));
  osim_scale_setup_free(su);
}

/* ---- OpenSim's ScaleTool on gait2354 (oracle case 09) --------------------------------- */
typedef struct {
  OsimScaleSetup *su;
  OsimModel *m;
  char *text;
  size_t len;
  ScaleResult *r;
} Case;

static Case run_case(void) {
  Case c = {0};
  HlError e;
  if (osim_scale_setup_read(oracle_file(CASE "setup/subject01_Setup_Scale.xml"), &c.su, &e) != HL_OK) fail_msg("%s", e.msg);
  size_t ml, kl;
  char *model = slurp(oracle_file(CASE "model/gait2354_simbody.osim"), &ml);
  char *marks = slurp(oracle_file(CASE "input/gait2354_Scale_MarkerSet.xml"), &kl);
  assert_int_equal(osim_merge_marker_set(model, ml, marks, kl, "markers.xml", &c.text, &c.len, &e), HL_OK);
  hl_free(model);
  hl_free(marks);
  c.m = parse(c.text, c.len, "gait2354_simbody.osim");
  assert_int_equal(c.m->nmarkers, 39);
  DataTable *t = NULL;
  if (data_table_read(oracle_file(CASE "input/subject01_static.trc"), NULL, &t, &e) != HL_OK) fail_msg("%s", e.msg);
  if (scale_compute(c.m, c.su, t, &c.r, &e) != HL_OK) fail_msg("%s", e.msg);
  data_table_free(t);
  assert_int_equal(c.r->nwarnings, 2); /* the setup's patella_r/l: not in this model, as OpenSim skips them */
  return c;
}
static void case_free(Case *c) {
  scale_result_free(c->r);
  osim_free(c->m);
  hl_free(c->text);
  osim_scale_setup_free(c->su);
}

static void test_setup_of_case09(void **state) {
  (void)state;
  OsimScaleSetup *s = NULL;
  HlError e;
  assert_int_equal(osim_scale_setup_read(oracle_file(CASE "setup/subject01_Setup_Scale.xml"), &s, &e), HL_OK);
  assert_string_equal(s->name, "subject01");
  near(s->mass, 72.6, 0, "mass", "");
  assert_int_equal(s->norder, 2);
  assert_int_equal(s->order[0], OSIM_SCALE_MEASUREMENTS);
  assert_int_equal(s->nmeasurements, 5);
  assert_int_equal(s->measurements[2].npairs, 2);
  assert_string_equal(s->measurements[2].pairs[1].b, "L.Knee.Lat");
  assert_int_equal(s->nscales, 4);
  assert_true(s->preserve_mass_distribution);
  near(s->time_range[1], 2, 0, "time range", "");
  assert_non_null(strstr(s->model_file, "setup/gait2354_simbody.osim")); /* relative to the setup */
  assert_true(s->placer_apply);
  assert_true(s->ntasks > 30);
  near(s->placer_time_range[1], 1.01, 0, "placer time range", "");
  osim_scale_setup_free(s);
}

static void test_factors_match_opensim(void **state) {
  (void)state;
  Case c = run_case();
  Arena a;
  arena_init(&a);
  OsimScale *ref = NULL;
  int n = 0;
  HlError e;
  assert_int_equal(osim_scale_set_read(oracle_file(CASE "reference/subject01_scaleSet_applied.xml"), &a, &ref, &n, &e), HL_OK);
  assert_int_equal(n, c.m->nbodies);
  double worst = 0;
  for (int i = 0; i < n; i++) {
    int b = osim_find_body(c.m, ref[i].segment);
    assert_true(b >= 0);
    for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(c.r->s[3 * b + k] - ref[i].s[k]));
  }
  print_message("scale factors vs OpenSim: max |diff| %.2e\n", worst);
  assert_true(worst < 1e-4);
  arena_free(&a);
  case_free(&c);
}

static void test_scaled_model_matches_opensim(void **state) {
  (void)state;
  Case c = run_case();
  HlError e;
  ScaleOptions opt = {.preserve_mass_distribution = c.su->preserve_mass_distribution, .mass = c.su->mass};
  assert_int_equal(scale_model(c.m, c.r, &opt, &e), HL_OK);
  OsimModel *ref = NULL;
  assert_int_equal(osim_read_file(oracle_file(CASE "reference/subject01_scaledOnly.osim"), &ref, &e), HL_OK);
  double w[5] = {0};
  for (int b = 0; b < ref->nbodies; b++) {
    int i = osim_find_body(c.m, ref->bodies[b].name);
    near_rel(c.m->bodies[i].mass, ref->bodies[b].mass, 1e-4, "mass", ref->bodies[b].name);
    w[0] = fmax(w[0], fabs(c.m->bodies[i].mass / ref->bodies[b].mass - 1));
    for (int k = 0; k < 3; k++) {
      near_rel(c.m->bodies[i].com[k], ref->bodies[b].com[k], 1e-4, "com", ref->bodies[b].name);
      near_rel(c.m->bodies[i].inertia[k], ref->bodies[b].inertia[k], 1e-4, "inertia", ref->bodies[b].name);
      if (ref->bodies[b].inertia[k]) w[1] = fmax(w[1], fabs(c.m->bodies[i].inertia[k] / ref->bodies[b].inertia[k] - 1));
    }
  }
  for (int j = 0; j < ref->njoints; j++) {
    int i = osim_find_joint(c.m, ref->joints[j].name);
    for (int k = 0; k < 3; k++) {
      near(c.m->joints[i].in_parent.p[k], ref->joints[j].in_parent.p[k], 1e-6, "parent frame", ref->joints[j].name);
      near(c.m->joints[i].in_child.p[k], ref->joints[j].in_child.p[k], 1e-6, "child frame", ref->joints[j].name);
      w[2] = fmax(w[2], fabs(c.m->joints[i].in_parent.p[k] - ref->joints[j].in_parent.p[k]));
    }
    for (int k = 0; k < 6; k++) same_fn(c.m->joints[i].axes[k].fn, ref->joints[j].axes[k].fn, ref->joints[j].name);
  }
  for (int u = 0; u < ref->nmuscles; u++) {
    int i = osim_find_muscle(c.m, ref->muscles[u].name);
    near_rel(c.m->muscles[i].optimal_fiber_length, ref->muscles[u].optimal_fiber_length, 1e-4, "l_opt", ref->muscles[u].name);
    near_rel(c.m->muscles[i].tendon_slack_length, ref->muscles[u].tendon_slack_length, 1e-4, "l_ts", ref->muscles[u].name);
    w[3] = fmax(w[3], fabs(c.m->muscles[i].optimal_fiber_length / ref->muscles[u].optimal_fiber_length - 1));
    w[3] = fmax(w[3], fabs(c.m->muscles[i].tendon_slack_length / ref->muscles[u].tendon_slack_length - 1));
  }
  for (int k = 0; k < ref->nmarkers; k++)
    for (int a = 0; a < 3; a++) w[4] = fmax(w[4], fabs(c.m->markers[k].location[a] - ref->markers[k].location[a]));
  print_message("scaled model vs OpenSim: mass rel %.1e, inertia rel %.1e, joint offsets %.1e m, muscle lengths rel %.1e, markers %.1e m\n",
                w[0], w[1], w[2], w[3], w[4]);
  assert_true(w[4] < 1e-6);
  /* the written model reads back as the scaled one */
  char *out = NULL;
  size_t olen = 0;
  OsimWriteOptions wo = {.name = c.su->name, .frame_scale = c.r->s};
  assert_int_equal(osim_write_memory(c.m, c.text, c.len, &wo, &out, &olen, &e), HL_OK);
  OsimModel *back = parse(out, olen, "written.osim");
  same_model(back, c.m, 1e-15);
  osim_free(back);
  hl_free(out);
  osim_free(ref);
  case_free(&c);
}

/* Marker placement on the scaled model: the moved markers sit on the averaged trial markers at
 * the static pose (to rounding), fixed ones stay; the pose agrees with OpenSim's on the
 * coordinates the markers fix (the setup's coordinate tasks hold the subtalar, mtp and lumbar
 * angles, which the reference pose, written by an older OpenSim, does not follow: docs/SCALE.md). */
static void test_marker_placement_case09(void **state) {
  (void)state;
  Case c = run_case();
  HlError e;
  ScaleOptions opt = {.preserve_mass_distribution = true, .mass = c.su->mass};
  assert_int_equal(scale_model(c.m, c.r, &opt, &e), HL_OK);
  DataTable *t = NULL;
  if (data_table_read(oracle_file(CASE "input/subject01_static.trc"), NULL, &t, &e) != HL_OK) fail_msg("%s", e.msg);
  ScalePlacement pl;
  if (scale_place_markers(c.m, c.su, t, NULL, &pl, &e) != HL_OK) fail_msg("%s", e.msg);
  assert_int_equal(pl.nmoved, 39);
  near(pl.time, 1.0, 1e-12, "pose time", "");
  /* the moved markers at the static pose: their averaged measured positions */
  PathModelFk *fk = NULL;
  assert_int_equal(path_model_fk_new(c.m, &fk, &e), HL_OK);
  PathFrame fr[32];
  assert_int_equal(path_model_fk(fk, pl.q, fr), 0);
  int first = 0, last = 0;
  while (t->time[first + 1] <= 1.0) first++;
  last = first;
  while (t->time[last] < 1.01) last++;
  double worst = 0;
  for (int k = 0; k < c.m->nmarkers; k++) {
    const OsimMarker *mk = &c.m->markers[k];
    char name[300];
    double g[3];
    for (int a = 0; a < 3; a++) {
      snprintf(name, sizeof name, "%s_%c", mk->name, "xyz"[a]);
      long col = data_table_find(t, name);
      assert_true(col >= 0);
      double s = 0;
      for (int i = first; i <= last; i++) s += data_table_col(t, (size_t)col)[i];
      g[a] = s / (last - first + 1);
    }
    const PathFrame *f = &fr[mk->body];
    for (int a = 0; a < 3; a++) {
      double x = f->p[a] + f->R[3 * a] * mk->location[0] + f->R[3 * a + 1] * mk->location[1] + f->R[3 * a + 2] * mk->location[2];
      worst = fmax(worst, fabs(x - g[a]));
    }
  }
  assert_true(worst < 1e-12);
  /* the static pose against OpenSim's on the coordinates the markers fix */
  DataTable *ref = NULL;
  if (data_table_read(oracle_file(CASE "reference/subject01_static_output.mot"), NULL, &ref, &e) != HL_OK) fail_msg("%s", e.msg);
  static const char *fixed_by_markers[] = {"pelvis_tx", "pelvis_ty", "pelvis_tz", "pelvis_tilt", "hip_flexion_r",
                                           "hip_flexion_l", "knee_angle_r", "knee_angle_l", "hip_adduction_r"};
  for (size_t i = 0; i < sizeof fixed_by_markers / sizeof *fixed_by_markers; i++) {
    int q = osim_find_coord(c.m, fixed_by_markers[i]);
    long col = data_table_find(ref, fixed_by_markers[i]);
    assert_true(q >= 0 && col >= 0);
    double d = fabs(pl.q[q] - data_table_col(ref, (size_t)col)[0]);
    bool tr = c.m->coords[q].motion == OSIM_MOTION_TRANSLATIONAL;
    if (d > (tr ? 1e-3 : 0.5 * M_PI / 180)) fail_msg("static pose %s: %.4g %s from OpenSim's", fixed_by_markers[i], tr ? d : d * 180 / M_PI, tr ? "m" : "deg");
  }
  data_table_free(ref);
  path_model_fk_free(fk);
  scale_placement_clear(&pl);
  data_table_free(t);
  case_free(&c);
}

/* Every oracle model (2.x, 3.x and 4.x layouts) written unchanged, and written after scaling
 * every body by non-uniform factors (uniform where a translational coupler needs them), reads
 * back as the model written. */
static void test_every_oracle_model_round_trips(void **state) {
  (void)state;
  static const char *models[] = {
      "01_gait10dof18musc_walk/model/subject01.osim", "01_gait10dof18musc_walk/model/subject01_v40000.osim",
      "03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp.osim",
      "04_rajagopal2015_run_muscle_geometry/model/subject01_RRA_Adjusted.osim",
      "05_arm26_elbow_flex/model/arm26.osim", "05_arm26_elbow_flex/model/arm26_v40000.osim",
      "07_double_pendulum_point_kinematics/model/double_pendulum.osim", "models/Rajagopal2016.osim",
      CASE "reference/subject01_simbody.osim"};
  for (size_t i = 0; i < sizeof models / sizeof *models; i++) {
    const char *p = oracle_file(models[i]);
    size_t len;
    char *text = slurp(p, &len);
    OsimModel *m = parse(text, len, p);
    char *out = NULL;
    size_t olen;
    HlError e;
    if (osim_write_memory(m, text, len, NULL, &out, &olen, &e) != HL_OK) fail_msg("%s", e.msg);
    OsimModel *back = parse(out, olen, p);
    same_model(back, m, 0);
    osim_free(back);
    hl_free(out);
    OsimScale *sc = calloc((size_t)m->nbodies, sizeof *sc);
    assert_non_null(sc);
    for (int b = 0; b < m->nbodies; b++) {
      sc[b] = (OsimScale){.segment = m->bodies[b].name, .s = {1.05 + 0.01 * (b % 3), 0.93, 1.1}, .apply = true};
    }
    OsimScaleSetup *su = manual_setup(m->nbodies, sc);
    ScaleResult *r = NULL;
    assert_int_equal(scale_compute(m, su, NULL, &r, &e), HL_OK);
    ScaleOptions opt = {.preserve_mass_distribution = false, .mass = 75};
    int st = scale_model(m, r, &opt, &e);
    if (st == HL_ERR_UNSUPPORTED) { /* a translational coupler: uniform factors */
      osim_free(m);
      m = parse(text, len, p);
      for (int b = 0; b < 3 * m->nbodies; b++) r->s[b] = 1.07;
      st = scale_model(m, r, &opt, &e);
    }
    if (st != HL_OK) fail_msg("%s", e.msg);
    OsimWriteOptions wo = {.frame_scale = r->s};
    if (osim_write_memory(m, text, len, &wo, &out, &olen, &e) != HL_OK) fail_msg("%s", e.msg);
    back = parse(out, olen, p);
    same_model(back, m, 1e-15);
    osim_free(back);
    hl_free(out);
    scale_result_free(r);
    manual_free(su);
    free(sc);
    osim_free(m);
    hl_free(text);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_manual_factors_scale_the_hopper),
      cmocka_unit_test(test_masses_by_volume_and_cylinder_inertia),
      cmocka_unit_test(test_written_model_reads_back),
      cmocka_unit_test(test_measurement_from_a_trial),
      cmocka_unit_test(test_unknown_body_in_a_scale_set),
      cmocka_unit_test(test_setup_errors),
      cmocka_unit_test(test_allocation_failures_are_clean),
      cmocka_unit_test(test_scale_subject_in_memory),
      cmocka_unit_test(test_setup_of_case09),
      cmocka_unit_test(test_factors_match_opensim),
      cmocka_unit_test(test_scaled_model_matches_opensim),
      cmocka_unit_test(test_marker_placement_case09),
      cmocka_unit_test(test_every_oracle_model_round_trips),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
