/* test_data_pipeline.c: gait events, cropping, the paper's and OpenSim's pipelines on case 01
 * (walking, IK + GRF) and case 05, trial loading and glob pairing. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/data.h"

#define CASE01 "01_gait10dof18musc_walk"
#define CASE05 "05_arm26_elbow_flex"

/* half-sine contacts of 0.3 s every 0.5 s, peak 200 N, at 1000 Hz, plus uniform noise of
 * +-3 N (the force rises only 2.1 N per sample at the threshold, so noise makes it cross
 * back and forth) */
static void hops(double *t, double *f, size_t n) {
  uint64_t r = 12345;
  for (size_t i = 0; i < n; i++) {
    t[i] = (double)i * 1e-3;
    double ph = fmod(t[i] - 0.1, 0.5);
    f[i] = t[i] >= 0.1 && ph < 0.3 ? 200 * sin(M_PI * ph / 0.3) : 0.0;
    r = r * 6364136223846793005ull + 1442695040888963407ull;
    f[i] += 6.0 * ((double)(r >> 11) / 9007199254740992.0 - 0.5);
  }
}

static void test_events_half_sines_with_hysteresis(void **state) {
  (void)state;
  enum { n = 2300 };
  static double t[n], f[n];
  hops(t, f, n);
  Arena a;
  arena_init(&a);
  DataEvents ev;
  assert_int_equal(data_events_detect(t, f, n, NULL, &a, &ev), 0);
  assert_int_equal(ev.ntd, 5); /* 0.1, 0.6, 1.1, 1.6, 2.1 */
  assert_int_equal(ev.nto, 4); /* the last contact runs past the end */
  double d = asin(20.0 / 200.0) * 0.3 / M_PI; /* time for the half-sine to reach 20 N */
  for (size_t k = 0; k < ev.ntd; k++) assert_true(fabs(ev.td[k] - (0.1 + 0.5 * k + d)) < 0.004);
  for (size_t k = 0; k < ev.nto; k++) assert_true(fabs(ev.to[k] - (0.4 + 0.5 * k - d)) < 0.004);
  /* without hysteresis the ripple makes spurious events */
  DataEventOptions o;
  data_event_defaults(&o);
  o.hysteresis = 0;
  o.min_contact = o.min_flight = 0;
  DataEvents bad;
  assert_int_equal(data_events_detect(t, f, n, &o, &a, &bad), 0);
  assert_true(bad.ntd > ev.ntd);
  /* cropping: touchdown_to_touchdown(before = 0.15 s) */
  DataCrop c = data_crop_td_to_td(0.15, 0.15);
  double t0, t1, a0, a1;
  assert_int_equal(data_crop_window(&c, &ev, 0, 2.299, &t0, &t1, &a0, &a1), 0);
  assert_true(fabs(a0 - ev.td[1]) < 1e-12); /* the first TD has only 0.1 s before it */
  assert_true(fabs(t0 - (ev.td[1] - 0.15)) < 1e-12 && fabs(t1 - (ev.td[2] + 0.15)) < 1e-12);
  c.which = 3; /* cycles from 0.6, 1.1, 1.6 s fit; a fourth does not */
  assert_int_equal(data_crop_window(&c, &ev, 0, 2.299, &t0, &t1, &a0, &a1), HL_ERR_EVENTS);
  arena_free(&a);
}

static int write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  fputs(text, f);
  return fclose(f);
}

static void test_trial_without_events_is_an_error_naming_it(void **state) {
  (void)state;
  char dir[] = "/tmp/hl_data_trialXXXXXX";
  assert_non_null(mkdtemp(dir));
  char kin[256], grf[256];
  snprintf(kin, sizeof kin, "%s/stand_01.mot", dir);
  snprintf(grf, sizeof grf, "%s/stand_01_grf.mot", dir);
  FILE *fk = fopen(kin, "w"), *fg = fopen(grf, "w");
  fprintf(fk, "Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\tknee_angle_r\n");
  fprintf(fg, "grf\nendheader\ntime\tground_force_vy\n");
  for (int i = 0; i < 100; i++) {
    fprintf(fk, "%g\t%g\n", i * 0.01, 10 * sin(i * 0.1));
    fprintf(fg, "%g\t%g\n", i * 0.01, 5.0); /* never reaches 20 N */
  }
  fclose(fk);
  fclose(fg);
  DataTrialSpec s;
  data_trial_spec_defaults(&s);
  s.kinematics = kin;
  s.grf = grf;
  s.body_mass = 70;
  DataTrial *T;
  HlError err;
  assert_int_equal(data_trial_load(&s, &T, &err), HL_ERR_EVENTS);
  assert_null(T);
  assert_non_null(strstr(err.msg, "trial 'stand_01': no touchdown found in 'ground_force_vy' (threshold 20 N)"));
  /* without cropping the same trial loads */
  s.crop.kind = DATA_CROP_NONE;
  assert_int_equal(data_trial_load(&s, &T, &err), 0);
  assert_int_equal(T->summary.ntouchdowns, 0);
  data_trial_free(T);
  unlink(kin);
  unlink(grf);
  rmdir(dir);
}

/* A synthetic hopping trial at 0.5 g: kinematics, GRF, support-system force, ID moments. */
static void test_hopping_trial_with_support_and_moments(void **state) {
  (void)state;
  char dir[] = "/tmp/hl_data_hopXXXXXX";
  assert_non_null(mkdtemp(dir));
  char kin[256], grf[256], sup[256], mom[256];
  snprintf(kin, sizeof kin, "%s/hop_01.mot", dir);
  snprintf(grf, sizeof grf, "%s/hop_01_grf.mot", dir);
  snprintf(sup, sizeof sup, "%s/hop_01_bwss.sto", dir);
  snprintf(mom, sizeof mom, "%s/hop_01_ID.sto", dir);
  FILE *fk = fopen(kin, "w"), *fg = fopen(grf, "w"), *fs = fopen(sup, "w"), *fm = fopen(mom, "w");
  fprintf(fk, "Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\tknee_angle_r\tpelvis_ty\n");
  fprintf(fg, "grf\nendheader\ntime\tground_force_vx\tground_force_vy\n");
  fprintf(fs, "bwss\nendheader\ntime\tsupport_force_vy\n");
  fprintf(fm, "Inverse Dynamics\nversion=1\ninDegrees=no\nendheader\ntime\tknee_angle_r_moment\n");
  for (int i = 0; i <= 1500; i++) { /* 1.5 s at 1000 Hz; contacts of 0.3 s every 0.5 s from 0.2 s */
    double t = i * 1e-3, ph = fmod(t - 0.2, 0.5);
    double f = t >= 0.2 && ph < 0.3 ? 700 * sin(M_PI * ph / 0.3) : 0;
    fprintf(fk, "%.4f\t%.8f\t%.8f\n", t, -30 + 20 * cos(2 * M_PI * 2 * t), 1.0 + 0.05 * sin(2 * M_PI * 2 * t));
    fprintf(fg, "%.4f\t%.8f\t%.8f\n", t, 0.05 * f, f);
    fprintf(fs, "%.4f\t%.8f\n", t, 343.35);
    fprintf(fm, "%.4f\t%.8f\n", t, 50 * sin(2 * M_PI * 2 * t) + (i % 2 ? 1 : -1)); /* jagged on purpose */
  }
  fclose(fk);
  fclose(fg);
  fclose(fs);
  fclose(fm);
  DataTrialSpec s;
  data_trial_spec_defaults(&s);
  s.kinematics = kin;
  s.grf = grf;
  s.support = sup;
  s.moments = mom;
  s.body_mass = 70;
  DataTrial *T;
  HlError err;
  if (data_trial_load(&s, &T, &err)) fail_msg("%s", err.msg);
  char line[512];
  data_trial_summary_format(T, line, sizeof line);
  print_message("%s\n", line);
  assert_string_equal(T->name, "hop_01");
  assert_int_equal(T->summary.ntouchdowns, 3);
  double d = asin(20.0 / 700.0) * 0.3 / M_PI;
  assert_true(fabs(T->summary.contact_time - (0.3 - 2 * d)) < 2e-3);
  assert_true(fabs(T->summary.hop_frequency - 2.0) < 1e-3);
  /* first usable cycle: TD at 0.2 s has 0.15 s before it */
  assert_true(fabs(T->summary.analysis0 - (0.2 + d)) < 1e-3 && fabs(T->summary.analysis1 - (0.7 + d)) < 1e-3);
  /* support force in body weights: 343.35 N / (70 kg * 9.81) = 0.5 BW */
  assert_non_null(T->support);
  assert_string_equal(T->support->names[0], "support_force");
  assert_string_equal(T->support->units[0], "BW");
  double v[3];
  data_reference_eval(T->support, 0, 0.5, 1, v);
  assert_true(fabs(v[0] - 0.5) < 1e-9 && fabs(v[1]) < 1e-6);
  /* moments come from ID of filtered data: interpolated, not filtered again */
  assert_non_null(T->moments);
  data_reference_eval(T->moments, 0, 0.501, 0, v);
  assert_true(fabs(v[0] - (50 * sin(2 * M_PI * 2 * 0.501) + 1)) < 1e-6);
  /* run outputs: references sampled over the window, summary with events */
  assert_int_equal(data_trial_write(T, dir, 0.01, &err), 0);
  char out[300];
  snprintf(out, sizeof out, "%s/hop_01_references.sto", dir);
  DataTable *ref;
  if (data_table_read(out, NULL, &ref, &err)) fail_msg("%s", err.msg);
  assert_int_equal(ref->ncols, 2 + 2 + 1 + 1);
  long kc = data_table_find(ref, "angles.knee_angle_r");
  assert_true(kc >= 0 && data_table_find(ref, "support.support_force") >= 0);
  assert_true(fabs(ref->time[0] - T->summary.window0) < 1e-12);
  data_reference_eval(T->angles, 0, ref->time[3], 0, v);
  assert_true(fabs(data_table_col(ref, (size_t)kc)[3] - v[0]) < 1e-12); /* written in degrees, read back in rad */
  data_table_free(ref);
  unlink(out);
  snprintf(out, sizeof out, "%s/hop_01_summary.txt", dir);
  FILE *fs2 = fopen(out, "r");
  assert_non_null(fs2);
  char buf[600] = "";
  size_t got = fread(buf, 1, sizeof buf - 1, fs2);
  fclose(fs2);
  assert_true(got > 0 && strstr(buf, "hop_01: 1.500 s, 3 touchdowns") && strstr(buf, "touchdowns: 0.20"));
  unlink(out);
  data_trial_free(T);
  /* body mass is needed to normalise forces */
  s.body_mass = 0;
  assert_int_equal(data_trial_load(&s, &T, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "no body mass"));
  unlink(kin);
  unlink(grf);
  unlink(sup);
  unlink(mom);
  rmdir(dir);
}

static DataTrial *load_case01(const char *pipeline, int crop) {
  DataTrialSpec s;
  data_trial_spec_defaults(&s);
  assert_int_equal(data_pipeline_named(pipeline, &s.pipeline), 0);
  s.kinematics = oracle_file(CASE01 "/reference/IK/subject01_walk_IK.mot");
  s.grf = oracle_file(CASE01 "/input/subject01_walk_grf.mot");
  s.moments = oracle_file(CASE01 "/reference/ID/subject01_walk_ID.sto");
  s.body_mass = 72.6; /* any positive mass; the test checks ratios */
  if (!crop) s.crop.kind = DATA_CROP_NONE;
  DataTrial *T;
  HlError err;
  if (data_trial_load(&s, &T, &err)) fail_msg("%s", err.msg);
  return T;
}

static void test_case01_unfiltered_reference_interpolates_samples(void **state) {
  (void)state;
  DataTrial *T = load_case01("none", 0);
  DataTable *ik;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(CASE01 "/reference/IK/subject01_walk_IK.mot"), NULL, &ik, &err), 0);
  double emax = 0;
  for (size_t c = 0; c < ik->ncols; c++) {
    long rc = data_reference_find(T->angles, ik->names[c]);
    assert_true(rc >= 0);
    for (size_t i = 0; i < ik->nrows; i++) {
      double d[3];
      data_reference_eval(T->angles, (size_t)rc, ik->time[i], 2, d);
      emax = fmax(emax, fabs(d[0] - data_table_col(ik, c)[i]));
    }
  }
  print_message("unfiltered B-spline reference vs IK samples: max |diff| %.2e\n", emax);
  assert_true(emax < 1e-12);
  data_table_free(ik);
  data_trial_free(T);
}

static void test_case01_paper_pipeline_filters_gently(void **state) {
  (void)state;
  DataTrial *T = load_case01("cowburn2024", 1);
  DataTrial *R = load_case01("none", 0);
  /* within the analysis window, 6 Hz filtered angles stay close to the raw ones */
  double worst = 0;
  const char *worst_name = "";
  for (size_t c = 0; c < T->angles->ncols; c++) {
    if (strcmp(T->angles->units[c], "rad")) continue;
    double se = 0;
    int k = 0;
    for (double t = T->summary.analysis0; t <= T->summary.analysis1; t += 0.005, k++) {
      double a[3], b[3];
      data_reference_eval(T->angles, c, t, 0, a);
      data_reference_eval(R->angles, c, t, 0, b);
      se += (a[0] - b[0]) * (a[0] - b[0]);
    }
    double rms = sqrt(se / k) * 180 / M_PI;
    if (rms > worst) {
      worst = rms;
      worst_name = T->angles->names[c];
    }
  }
  print_message("6 Hz paper filter: worst RMS change %.3f deg (%s)\n", worst, worst_name);
  assert_true(worst < 1.0);
  /* forces are in body weights: peak vertical GRF of walking ~ 1.0-1.3 BW */
  long vy = data_reference_find(T->grf, "ground_force_vy");
  assert_string_equal(T->grf->units[vy], "BW");
  double peak = 0;
  for (double t = 0; t <= 2.5; t += 0.002) {
    double d[3];
    data_reference_eval(T->grf, (size_t)vy, t, 0, d);
    peak = fmax(peak, d[0]);
  }
  print_message("peak vertical GRF %.3f BW\n", peak);
  assert_true(peak > 0.9 && peak < 1.3);
  /* window: 0.15 s before the first usable right touchdown to 0.15 s after the next */
  assert_true(fabs(T->summary.window0 - (T->summary.analysis0 - 0.15)) < 1e-12);
  assert_true(fabs(T->summary.window1 - (T->summary.analysis1 + 0.15)) < 1e-12);
  assert_true(T->angles->t0 == T->summary.window0);
  /* sampled tables of q, qdot, qddot */
  double ts[5];
  for (int i = 0; i < 5; i++) ts[i] = T->summary.analysis0 + 0.1 * i;
  DataTable *q, *qd, *qdd;
  assert_int_equal(data_reference_sample(T->angles, ts, 5, &q, &qd, &qdd), 0);
  assert_string_equal(qd->units[data_table_find(qd, "knee_angle_r")], "rad/s");
  /* derivatives agree with central differences of the spline itself */
  long kc = data_reference_find(T->angles, "knee_angle_r");
  double h = 1e-5, a[3], b[3];
  data_reference_eval(T->angles, (size_t)kc, ts[2] + h, 0, a);
  data_reference_eval(T->angles, (size_t)kc, ts[2] - h, 0, b);
  assert_true(fabs((a[0] - b[0]) / (2 * h) - qd->data[(size_t)kc * 5 + 2]) < 1e-6);
  data_table_free(q);
  data_table_free(qd);
  data_table_free(qdd);
  data_trial_free(T);
  data_trial_free(R);
}

/* touchdowns found by a plain scan of the raw GRF record: first sample >= 20 N after >= 50 ms
 * below 15 N */
static size_t raw_touchdowns(const DataTable *g, const char *col, double *out) {
  long c = data_table_find(g, col);
  const double *f = data_table_col(g, (size_t)c);
  size_t k = 0, below = 0;
  for (size_t i = 0; i < g->nrows; i++) {
    if (f[i] >= 20 && below >= 30) out[k++] = g->time[i];
    if (f[i] < 15) below++;
    else if (f[i] >= 20) below = 0;
  }
  return k;
}

static void test_case01_events_match_the_grf_record(void **state) {
  (void)state;
  DataTrial *T = load_case01("cowburn2024", 1);
  DataTable *g;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(CASE01 "/input/subject01_walk_grf.mot"), NULL, &g, &err), 0);
  double raw[16];
  size_t nr = raw_touchdowns(g, "ground_force_vy", raw);
  assert_int_equal(nr, T->events.ntd);
  for (size_t k = 0; k < nr; k++) {
    print_message("right heel-strike %zu: %.4f s (raw record %.4f s)\n", k, T->events.td[k], raw[k]);
    assert_true(T->events.td[k] <= raw[k] + 1e-12 && raw[k] - T->events.td[k] < 0.0018);
  }
  char line[512];
  data_trial_summary_format(T, line, sizeof line);
  print_message("%s\n", line);
  /* walking: stance 0.5-0.9 s, stride 0.9-1.4 s (cadence 85-135 steps/min) */
  assert_true(T->summary.contact_time > 0.5 && T->summary.contact_time < 0.9);
  assert_true(T->summary.cycle_time > 0.9 && T->summary.cycle_time < 1.4);
  double cadence = 2 * 60 * T->summary.hop_frequency;
  print_message("cadence %.1f steps/min, duty factor %.2f\n", cadence, T->summary.contact_time / T->summary.cycle_time);
  assert_true(cadence > 85 && cadence < 135);
  assert_true(T->summary.contact_time / T->summary.cycle_time > 0.5); /* walking: double support */
  /* the left foot strikes between two right strikes */
  Arena a;
  arena_init(&a);
  DataEvents left;
  long lc = data_table_find(g, "1_ground_force_vy");
  assert_int_equal(data_events_detect(g->time, data_table_col(g, (size_t)lc), g->nrows, NULL, &a, &left), 0);
  int between = 0;
  for (size_t k = 0; k < left.ntd; k++)
    between |= left.td[k] > T->summary.analysis0 && left.td[k] < T->summary.analysis1;
  assert_true(between);
  arena_free(&a);
  data_table_free(g);
  data_trial_free(T);
}

static void check_opensim_grid(const char *ik_path, const char *id_path) {
  DataTable *ik, *id;
  HlError err;
  assert_int_equal(data_table_read(ik_path, NULL, &ik, &err), 0);
  assert_int_equal(data_table_read(id_path, NULL, &id, &err), 0);
  DataPipeline p;
  data_pipeline_named("opensim", &p);
  DataReference *r;
  if (data_reference_build(ik, NULL, 0, DATA_ROLE_KINEMATICS, &p, 0, &r, &err)) fail_msg("%s", err.msg);
  print_message("%s: grid %zu rows from %.8f (ID file: %zu rows from %.8f)\n", ik_path, r->ngrid, r->grid[0],
                id->nrows, id->time[0]);
  assert_int_equal(r->ngrid, id->nrows);
  double e = 0;
  for (size_t i = 0; i < id->nrows; i++) e = fmax(e, fabs(r->grid[i] - id->time[i]));
  assert_true(e < 6e-9); /* the ID file prints 8 decimals */
  /* filtered values stay close to the data at the data times (filter aside: 6 Hz on slow motion) */
  double dmax = 0;
  for (size_t c = 0; c < ik->ncols; c++)
    for (size_t i = ik->nrows / 10; i < ik->nrows * 9 / 10; i++) {
      double d[3];
      data_reference_eval(r, c, ik->time[i], 0, d);
      dmax = fmax(dmax, fabs(d[0] - data_table_col(ik, c)[i]) / (strcmp(ik->units[c], "rad") ? 1 : M_PI / 180));
    }
  print_message("  OpenSim-filtered vs raw (deg or m): max %.3f\n", dmax);
  data_reference_free(r);
  data_table_free(ik);
  data_table_free(id);
}

/* OpenSim's padded, resampled grid is visible in its ID output times: reproduce it exactly. */
static void test_opensim_path_reproduces_id_time_grid(void **state) {
  (void)state;
  check_opensim_grid(oracle_file(CASE01 "/reference/IK/subject01_walk_IK.mot"), oracle_file(CASE01 "/reference/ID/subject01_walk_ID.sto"));
  check_opensim_grid(oracle_file(CASE05 "/reference/IK/arm26_InverseKinematics.mot"),
                     oracle_file(CASE05 "/reference/ID/FilteredResults/arm26_InverseDynamics.sto"));
  /* GRF in the OpenSim path: cubic natural interpolation, no filter, forces in N */
  DataTrial *T = load_case01("opensim", 0);
  DataTable *g;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(CASE01 "/input/subject01_walk_grf.mot"), NULL, &g, &err), 0);
  double e = 0;
  for (size_t c = 0; c < g->ncols; c++)
    for (size_t i = 0; i < g->nrows; i++) {
      double d[3];
      data_reference_eval(T->grf, c, g->time[i], 0, d);
      e = fmax(e, fabs(d[0] - data_table_col(g, c)[i]));
    }
  assert_true(e < 1e-9);
  assert_string_equal(T->grf->units[data_reference_find(T->grf, "ground_force_vy")], "N");
  data_table_free(g);
  data_trial_free(T);
}

/* Two wildcards: each capture comes back in order and fills the partner pattern. */
static void test_wild_match_and_fill_two_wildcards(void **state) {
  (void)state;
  char cap[DATA_WILD_CAP], out[64];
  assert_int_equal(data_wild_match("s*_hop_?_*.mot", "s12_hop_a_03.mot", cap, sizeof cap), 1);
  assert_string_equal(cap, "12\x1f" "a\x1f" "03\x1f");
  assert_int_equal(data_wild_fill("s*_hop_?_*_grf.mot", cap, out, sizeof out), 0);
  assert_string_equal(out, "s12_hop_a_03_grf.mot");
  assert_int_equal(data_wild_match("s*_hop_*.mot", "s1_walk_2.mot", NULL, 0), 0);
  assert_int_equal(data_wild_fill("s*_hop_?_*_grf.mot", cap, out, 8), -1); /* too small */
}

static void test_glob_pairs_by_wildcard_parts(void **state) {
  (void)state;
  char dir[] = "/tmp/hl_data_globXXXXXX";
  assert_non_null(mkdtemp(dir));
  const char *files[] = {"hop_0.17g_01.mot", "hop_0.17g_01_grf.mot", "hop_0.17g_02.mot",
                         "hop_0.17g_02_grf.mot", "hop_0.17g_03.mot", "hop_0.25g_01.mot"};
  char path[512];
  for (size_t i = 0; i < 6; i++) {
    snprintf(path, sizeof path, "%s/%s", dir, files[i]);
    assert_int_equal(write_file(path, "x\n"), 0);
  }
  Arena a;
  arena_init(&a);
  DataPairs P;
  HlError err;
  assert_int_equal(data_glob_pairs(dir, "hop_0.17g_*.mot", "hop_0.17g_*_grf.mot", &a, &P, &err), 0);
  assert_int_equal(P.n, 3);
  assert_non_null(strstr(P.kin[0], "hop_0.17g_01.mot"));
  assert_non_null(strstr(P.other[0], "hop_0.17g_01_grf.mot"));
  assert_non_null(strstr(P.other[1], "hop_0.17g_02_grf.mot"));
  assert_null(P.other[2]); /* 03 has no force file */
  assert_int_equal(data_glob_pairs(dir, "walk_*.mot", NULL, &a, &P, &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "no file matches"));
  arena_free(&a);
  for (size_t i = 0; i < 6; i++) {
    snprintf(path, sizeof path, "%s/%s", dir, files[i]);
    unlink(path);
  }
  rmdir(dir);
}

/* Allocation k = 1, 2, ... fails: every pipeline returns HL_ERR_NOMEM cleanly (ASan checks
 * for leaks), until the run needs no more allocations and succeeds. */
static void test_allocation_failures_in_pipelines(void **state) {
  (void)state;
  char grf[] = "/tmp/hl_data_allocXXXXXX";
  int fd = mkstemp(grf);
  assert_true(fd >= 0);
  FILE *f = fdopen(fd, "w");
  fprintf(f, "grf\nendheader\ntime\tground_force_vx\tground_force_vy\n");
  for (int i = 0; i <= 200; i++) { /* contacts 0.2-0.45 s and 0.6-0.85 s */
    double t = i * 0.005, fy = (t > 0.2 && t < 0.45) || (t > 0.6 && t < 0.85) ? 600 : 0;
    fprintf(f, "%.4f\t%g\t%g\n", t, 0.1 * fy, fy);
  }
  fclose(f);
  const char *names[3] = {"cowburn2024", "opensim", "none"};
  for (int pi = 0; pi < 3; pi++) {
    DataTrialSpec s;
    data_trial_spec_defaults(&s);
    data_pipeline_named(names[pi], &s.pipeline);
    s.kinematics = oracle_file(CASE05 "/reference/IK/arm26_InverseKinematics.mot");
    s.grf = grf;
    s.name = "alloc";
    s.body_mass = 72.6;
    long k;
    for (k = 1; k < 100000; k++) {
      DataTrial *T = NULL;
      HlError err;
      hl_alloc_fail_at(k);
      int st = data_trial_load(&s, &T, &err);
      hl_alloc_fail_at(0);
      if (st == 0) {
        data_trial_free(T);
        break;
      }
      if (st != HL_ERR_NOMEM) fail_msg("allocation %ld: status %d (%s)", k, st, err.msg);
      assert_null(T);
    }
    print_message("%s: clean failure at each of the %ld allocations\n", names[pi], k - 1);
  }
  unlink(grf);
}

static void test_vertical_force_column_per_foot(void **state) {
  (void)state;
  DataTable *g;
  HlError err;
  assert_int_equal(data_table_read(oracle_file(CASE01 "/input/subject01_walk_grf.mot"), NULL, &g, &err), 0);
  assert_string_equal(g->names[data_find_vertical_force(g, NULL)], "ground_force_vy");
  assert_string_equal(g->names[data_find_vertical_force(g, "left")], "1_ground_force_vy");
  data_table_free(g);
  assert_int_equal(data_table_read(oracle_file("03_joint_reaction_gait2392/input/subject01_walk1_grf.mot"), NULL, &g, &err), 0);
  assert_string_equal(g->names[data_find_vertical_force(g, "right")], "right_foot_force_vy");
  assert_string_equal(g->names[data_find_vertical_force(g, "left")], "left_foot_force_vy");
  data_table_free(g);
  /* a left-foot crop of case 01 starts at a left heel-strike */
  DataTrialSpec s;
  data_trial_spec_defaults(&s);
  s.kinematics = oracle_file(CASE01 "/reference/IK/subject01_walk_IK.mot");
  s.grf = oracle_file(CASE01 "/input/subject01_walk_grf.mot");
  s.body_mass = 72.6;
  s.foot = "left";
  s.crop.after = 0.0; /* the second left strike is 0.04 s before the end of the recording */
  DataTrial *T;
  if (data_trial_load(&s, &T, &err)) fail_msg("%s", err.msg);
  print_message("left foot: analysis %.4f..%.4f s\n", T->summary.analysis0, T->summary.analysis1);
  assert_true(fabs(T->summary.analysis0 - 1.245) < 0.002);
  data_trial_free(T);
}

static void test_pipeline_names(void **state) {
  (void)state;
  DataPipeline p;
  assert_int_equal(data_pipeline_named("cowburn2024", &p), 0);
  assert_true(p.kind == DATA_PIPE_COWBURN2024 && p.order == 2 && p.cutoff == 6 && p.normalise_forces);
  assert_int_equal(data_pipeline_named("opensim", &p), 0);
  assert_true(p.kind == DATA_PIPE_OPENSIM && p.order == 3);
  assert_int_equal(data_pipeline_named("bogus", &p), HL_ERR_INPUT);
}

/* OpenSim's ID tool splines kinematics with GCVSplineSet(5, ...) whether or not it filters
 * (quintic natural splines), and ExternalForce data with cubic ones: the "opensim" pipeline
 * must do the same (the unfiltered case was once cubic). A quintic spline interpolates the raw
 * samples of a smooth signal and its second derivative matches the analytic one. */
static void test_opensim_unfiltered_kinematics_quintic(void **state) {
  (void)state;
  enum { N = 101 };
  const char *names[2] = {"knee_angle_r", "ground_force_vy"};
  DataTable *tab = data_table_new(N, 2, names, NULL);
  assert_non_null(tab);
  for (size_t i = 0; i < N; i++) {
    tab->time[i] = 0.01 * (double)i;
    data_table_col(tab, 0)[i] = sin(2 * M_PI * tab->time[i]);
    data_table_col(tab, 1)[i] = 700 + 100 * sin(2 * M_PI * tab->time[i]);
  }
  DataPipeline p;
  assert_int_equal(data_pipeline_named("opensim", &p), 0);
  for (int filtered = 0; filtered < 2; filtered++) {
    p.cutoff = filtered ? 6 : 0;
    DataReference *k = NULL, *g = NULL;
    HlError err;
    const char *kc[1] = {"knee_angle_r"}, *gc[1] = {"ground_force_vy"};
    assert_int_equal(data_reference_build(tab, kc, 1, DATA_ROLE_KINEMATICS, &p, 0, &k, &err), 0);
    assert_int_equal(data_reference_build(tab, gc, 1, DATA_ROLE_FORCES, &p, 0, &g, &err), 0);
    assert_int_equal(k->splines[0]->degree, 5);
    assert_int_equal(g->splines[0]->degree, 3);
    if (!filtered) {
      double d[3], e0 = 0, e2 = 0;
      for (size_t i = 0; i < N; i++) {
        data_reference_eval(k, 0, tab->time[i], 0, d);
        e0 = fmax(e0, fabs(d[0] - data_table_col(tab, 0)[i]));
      }
      for (double t = 0.2; t <= 0.8; t += 0.013) { /* away from the natural ends */
        data_reference_eval(k, 0, t, 2, d);
        e2 = fmax(e2, fabs(d[2] + 4 * M_PI * M_PI * sin(2 * M_PI * t)));
      }
      assert_true(e0 < 1e-9);
      assert_true(e2 < 1e-3 * 4 * M_PI * M_PI);
    }
    data_reference_free(k);
    data_reference_free(g);
  }
  data_table_free(tab);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_events_half_sines_with_hysteresis),
      cmocka_unit_test(test_trial_without_events_is_an_error_naming_it),
      cmocka_unit_test(test_hopping_trial_with_support_and_moments),
      cmocka_unit_test(test_case01_unfiltered_reference_interpolates_samples),
      cmocka_unit_test(test_case01_paper_pipeline_filters_gently),
      cmocka_unit_test(test_case01_events_match_the_grf_record),
      cmocka_unit_test(test_opensim_path_reproduces_id_time_grid),
      cmocka_unit_test(test_glob_pairs_by_wildcard_parts),
      cmocka_unit_test(test_wild_match_and_fill_two_wildcards),
      cmocka_unit_test(test_allocation_failures_in_pipelines),
      cmocka_unit_test(test_vertical_force_column_per_foot),
      cmocka_unit_test(test_pipeline_names),
      cmocka_unit_test(test_opensim_unfiltered_kinematics_quintic),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
