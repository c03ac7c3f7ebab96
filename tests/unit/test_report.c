/* test_report.c: report tables (exact text), condition order, figures on odd data, the
 * output directory and option errors. */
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

#include "hypoload/report.h"
#include "hypoload/results.h"

static char *render(void (*fn)(FILE *, const Results *, ReportFormat), const Results *r, ReportFormat fmt) {
  char *buf = NULL;
  size_t n = 0;
  FILE *f = open_memstream(&buf, &n);
  assert_non_null(f);
  fn(f, r, fmt);
  fclose(f);
  return buf;
}

/* Two conditions given in decreasing gravity, plus one without a gravity level. */
static Results *tiny(void) {
  Results *r = results_new("tiny");
  const char *joints[] = {"hip", "knee"};
  const char *muscles[] = {"RF", "VL"};
  results_set_joints(r, joints, 2);
  results_set_muscles(r, muscles, 2);
  ResultsCondition *c = results_condition_get(r, "earth", 1.0);
  c->njobs = 2;
  c->grf_peak = (ResultsStat){2.756, 0.151, 2};
  c->grf_impulse = (ResultsStat){0.5712, 0.004, 2};
  c->njm_peak[0] = (ResultsStat){-0.6, 0.1, 2};
  c->jrf_impulse[1] = (ResultsStat){3.0, 0.5, 2};
  c = results_condition_get(r, "moon, \"low\"", 0.17);
  c->njobs = 1;
  c->grf_peak = (ResultsStat){0.67, 0, 1};
  c->grf_impulse = (ResultsStat){0.09, 0, 1};
  c->has_prescription = 1;
  c->rx = (AdaptPrescription){1, 3000, 0, 0.01, 0.5, 84, 3, 252, 3024, 5484, 0, 1.02, ADAPT_OK};
  results_condition_get(r, "unlabelled", NAN);
  return r;
}

static void test_report_condition_order_by_gravity(void **state) {
  (void)state;
  Results *r = tiny();
  size_t order[3];
  report_condition_order(r, order);
  assert_int_equal(order[0], 1); /* 0.17 g */
  assert_int_equal(order[1], 0); /* 1 g */
  assert_int_equal(order[2], 2); /* no gravity: last */
  results_free(r);
}

static void test_report_table1_markdown_and_csv(void **state) {
  (void)state;
  Results *r = tiny();
  char *md = render(report_table1, r, REPORT_MD);
  const char *want_md =
      "Table 1. Vertical ground reaction force per hopping cycle (mean ± SD over trials).\n\n"
      "| condition | n | peak (BW) | impulse (BW·s) |\n"
      "|---|---|---|---|\n"
      "| 0.17 g | 1 | 0.67 ± 0.00 | 0.09 ± 0.00 |\n"
      "| 1 g | 2 | 2.76 ± 0.15 | 0.57 ± 0.00 |\n"
      "| unlabelled | 0 | – | – |\n\n";
  assert_string_equal(md, want_md);
  char *csv = render(report_table1, r, REPORT_CSV);
  const char *want_csv =
      "condition,gravity,n,grf_peak_mean,grf_peak_sd,grf_impulse_mean,grf_impulse_sd\n"
      "\"moon, \"\"low\"\"\",0.17,1,0.67,0,0.09,0\n"
      "earth,1,2,2.756,0.151,0.5712,0.004\n"
      "unlabelled,,0,,,,\n";
  assert_string_equal(csv, want_csv);
  free(md);
  free(csv);
  results_free(r);
}

static void test_report_table2_rows_per_quantity(void **state) {
  (void)state;
  Results *r = tiny();
  char *csv = render(report_table2, r, REPORT_CSV);
  assert_non_null(strstr(csv, "quantity,condition,gravity,n,hip_peak_mean,hip_peak_sd,hip_impulse_mean,hip_impulse_sd,"
                              "knee_peak_mean,knee_peak_sd,knee_impulse_mean,knee_impulse_sd\n"));
  assert_non_null(strstr(csv, "NJM,earth,1,2,-0.6,0.1,,,,,,\n"));
  assert_non_null(strstr(csv, "JRF,earth,1,2,,,,,,,3,0.5\n"));
  /* NJM rows come first, then JRF: 1 header + 3 + 3 lines */
  int lines = 0;
  for (char *p = csv; *p; p++) lines += *p == '\n';
  assert_int_equal(lines, 7);
  char *html = render(report_table2, r, REPORT_HTML);
  assert_non_null(strstr(html, "<table id=\"table2\">"));
  assert_non_null(strstr(html, "<tr><td>NJM</td><td>0.17 g</td><td>1</td>"));
  assert_non_null(strstr(html, "<tr><td>NJM</td><td>unlabelled</td><td>0</td>"));
  assert_non_null(strstr(html, "<td>-0.60 ± 0.10</td>"));
  free(csv);
  free(html);
  results_free(r);
}

static void test_report_prescription_and_quadriceps(void **state) {
  (void)state;
  Results *r = tiny();
  char *csv = render(report_prescription, r, REPORT_CSV);
  assert_string_equal(csv,
                      "condition,gravity,hops,reps_mean,reps_sd,sets_per_session,sessions,weekly_sets,weekly_reps,"
                      "session_time_s,c_end,feasible,reps_low,reps_high,sets_low,sets_high\n"
                      "\"moon, \"\"low\"\"\",0.17,1,3000,0,84,3,252,3024,5484,1.02,no,,,,\n"); /* one hop: no band */
  char *md = render(report_prescription, r, REPORT_MD);
  assert_non_null(strstr(md, "| 0.17 g | 1 | 3000 ± 0 | 84 | 3 | 252 | 3024 | 91.4 | 1.0200 | no |"));
  assert_non_null(strstr(md, "| no | Not feasible as one session: 84 sets of 12"));
  /* five hops, 252 +- 30: 222-282 repetitions, 7-8 sets of 12 over 3 sessions */
  ResultsCondition *c = results_condition_get(r, "moon, \"low\"", 0.17);
  c->rx.n_hops = 5, c->rx.reps_mean = 252, c->rx.reps_sd = 30;
  free(md);
  md = render(report_prescription, r, REPORT_MD);
  assert_non_null(strstr(md, "| 222–282 reps: 7–8 sets |"));
  free(csv);
  csv = render(report_prescription, r, REPORT_CSV);
  assert_non_null(strstr(csv, ",222,282,7,8\n"));
  char *q = render(report_quadriceps, r, REPORT_CSV);
  assert_non_null(strstr(q, "condition,gravity,n,RF_peak_mean,RF_peak_sd,VL_peak_mean,VL_peak_sd,sum_peak_mean,sum_peak_sd\n"));
  free(csv);
  free(md);
  free(q);
  results_free(r);
}

static void test_report_jobs_table_shows_failures(void **state) {
  (void)state;
  Results *r = tiny();
  ResultsJob *j = results_job_add(r, "s1", "earth", "hop|1", "zero");
  j->status = RESULTS_JOB_FAILED;
  j->ipopt_status = -1;
  j->ipopt_message = results_strdup(r, "Maximum_Iterations_Exceeded");
  j->message = results_strdup(r, "max violation <3e-2> in hill[4]");
  char *md = render(report_jobs, r, REPORT_MD);
  assert_non_null(strstr(md, "| s1 | earth | hop\\|1 | zero | failed | no | -1 (Maximum_Iterations_Exceeded) | 0 | – | – | – | – | max violation <3e-2> in hill[4] |"));
  char *html = render(report_jobs, r, REPORT_HTML);
  assert_non_null(strstr(html, "max violation &lt;3e-2&gt; in hill[4]"));
  free(md);
  free(html);
  /* a checked job shows its light and reason; the caption counts the kept jobs' warnings */
  j = results_job_add(r, "s1", "earth", "hop2", "data");
  j->status = RESULTS_JOB_CONVERGED;
  j->kept = 1;
  j->check.done = 1;
  j->check.light = RESULTS_LIGHT_WARNING;
  j->check.reason = results_strdup(r, "res_knee_angle_r upper 50");
  md = render(report_jobs, r, REPORT_MD);
  assert_non_null(strstr(md, "| WARNING: res_knee_angle_r upper 50 |"));
  assert_non_null(strstr(md, "Kept jobs: 1, of which 1 checked: 1 carry warnings, 0 failures."));
  char *csv = render(report_jobs, r, REPORT_CSV);
  assert_non_null(strstr(csv, ",message,check,check_reason\n"));
  assert_non_null(strstr(csv, ",warning,res_knee_angle_r upper 50\n"));
  free(md);
  free(csv);
  results_free(r);
}

static void tmpdir(char *buf, size_t n, const char *stem) {
  snprintf(buf, n, "/tmp/test_report_%ld_%s", (long)getpid(), stem);
}

static void rm_rf(const char *dir) {
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

static void test_report_figures_skip_absent_groups_and_survive_odd_data(void **state) {
  (void)state;
  Results *r = tiny();
  ResultsJob *j = results_job_add(r, "s1", "earth", "t1", "data");
  j->status = RESULTS_JOB_CONVERGED;
  j->kept = 1;
  j->body_mass = 70;
  j->t0 = 0;
  j->t1 = 1;
  enum { N = 5 };
  double t[N] = {0, 0.25, 0.5, 0.75, 1};
  double x[3 * N] = {0, 1, NAN, 1, 0, /* a gap */ 1e300, -1e300, 1e300, 0, 1, /* beyond plotting */
                     1e16, 1e16 + 2, 1e16, 1e16 + 4, 1e16};       /* tiny range at a large value */
  const char *nm[] = {"vertical", "hip", "knee"}, *gr[] = {"grf", "moment", "angle"};
  assert_int_equal(results_series_set(r, j, N, t, 3, nm, gr, NULL, x), 0);
  char dir[256];
  tmpdir(dir, sizeof dir, "fig");
  mkdir(dir, 0777);
  ReportOptions o;
  report_options_default(&o);
  HlError err;
  ReportDrawn d;
  for (size_t i = 0; i < report_figure_count(); i++) {
    const ReportFigure *fig = report_figure_at(i);
    int st = report_figure_write(r, &o, fig, dir, &d, &err);
    if (st) fail_msg("%s: %s", fig->name, err.msg);
    int expect = strcmp(fig->group, "grf") == 0 || strcmp(fig->group, "moment") == 0 || strcmp(fig->group, "angle") == 0;
    assert_int_equal(d.drawn, expect);
    char path[400];
    snprintf(path, sizeof path, "%s/%s.png", dir, fig->name);
    assert_int_equal(access(path, F_OK) == 0, expect);
  }
  assert_null(report_figure_at(report_figure_count()));
  o.cycle_points = 1;
  assert_int_equal(report_figure_write(r, &o, report_figure_at(0), dir, &d, &err), HL_ERR_INPUT);
  report_options_default(&o);
  char bad[300];
  snprintf(bad, sizeof bad, "%s/missing/dir", dir);
  assert_true(report_figure_write(r, &o, report_figure_at(0), bad, &d, &err) < 0);
  assert_non_null(strstr(err.msg, "missing/dir/grf.png"));
  rm_rf(dir);
  results_free(r);
}

/* The mesh-check figure: drawn when kept jobs carry mesh findings (one beyond the tolerance, one
 * whose re-solve did not converge), counted in the page's caption; absent without findings. */
static void test_report_mesh_figure(void **state) {
  (void)state;
  Results *r = tiny();
  char dir[256], path[400];
  tmpdir(dir, sizeof dir, "mesh");
  ReportOptions o;
  report_options_default(&o);
  o.svg = 0, o.png_scale = 0.5;
  HlError err;
  assert_int_equal(report_write(r, &o, dir, &err), HL_OK); /* no job: no mesh figure */
  snprintf(path, sizeof path, "%s/figures/mesh.png", dir);
  assert_int_not_equal(access(path, F_OK), 0);
  const ResultsFinding small[2] = {{"knee JRF peak", "", -1, 100, 1.0, 1.01, 0.01, 0}, {"repetitions", "stimulus", -1, 100, 2, 2, 0, 0}};
  const ResultsFinding big[2] = {{"knee JRF peak", "", -1, 100, 1.0, 1.2, 0.2, 0}, {"repetitions", "stimulus", -1, 100, 2, 2.1, -0.05, 0}};
  const ResultsFinding none[1] = {{"the 100-interval re-solve (IPOPT status -1)", "", -1, 100, NAN, NAN, NAN, 1}};
  const ResultsFinding *f[4] = {small, big, none, big};
  size_t nf[4] = {2, 2, 1, 2};
  const char *cond[4] = {"earth", "earth", "moon, \"low\"", "earth"};
  for (int i = 0; i < 4; i++) {
    char trial[16];
    snprintf(trial, sizeof trial, "t%d", i);
    ResultsJob *j = results_job_add(r, "s1", cond[i], trial, "data");
    j->status = RESULTS_JOB_CONVERGED;
    j->kept = i < 3; /* the fourth is not kept: not drawn, not counted */
    assert_int_equal(results_findings_set(r, &j->check.mesh, &j->check.nmesh, f[i], nf[i]), 0);
  }
  assert_int_equal(report_write(r, &o, dir, &err), HL_OK);
  assert_int_equal(access(path, F_OK), 0);
  snprintf(path, sizeof path, "%s/report.html", dir);
  FILE *fp = fopen(path, "r");
  assert_non_null(fp);
  static char html[1 << 16];
  size_t n = fread(html, 1, sizeof html - 1, fp);
  fclose(fp);
  html[n] = 0;
  assert_non_null(strstr(html, "id=\"fig-mesh\""));
  assert_non_null(strstr(html, "3 kept jobs compared, 1 beyond the tolerance, 1 re-solves not converged"));
  rm_rf(dir);
  results_free(r);
}

static void test_report_write_creates_nested_dir_and_refuses_a_file(void **state) {
  (void)state;
  Results *r = tiny();
  char dir[256], nested[300];
  tmpdir(dir, sizeof dir, "out");
  snprintf(nested, sizeof nested, "%s/a/b", dir);
  ReportOptions o;
  report_options_default(&o);
  o.figures = 0;
  HlError err;
  assert_int_equal(report_write(r, &o, nested, &err), HL_OK);
  char path[400];
  const char *files[] = {"table1_grf.md", "table2_joints.csv", "quadriceps.md", "prescription.csv", "jobs.md", "report.html"};
  for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
    snprintf(path, sizeof path, "%s/%s", nested, files[i]);
    assert_int_equal(access(path, F_OK), 0);
  }
  snprintf(path, sizeof path, "%s/table1_grf.md", nested);
  assert_int_equal(report_write(r, &o, path, &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "table1_grf.md"));
  rm_rf(dir);
  results_free(r);
}

static void test_report_write_survives_allocation_failures(void **state) {
  (void)state;
  Results *r = tiny();
  ResultsJob *j = results_job_add(r, "s1", "earth", "t1", "data");
  j->status = RESULTS_JOB_CONVERGED;
  j->kept = 1;
  j->body_mass = 70;
  j->t0 = 0;
  j->t1 = 1;
  double t[3] = {0, 0.5, 1}, x[6] = {0, 1, 0, 10, 20, 10};
  const char *nm[] = {"vertical", "RF"}, *gr[] = {"grf", "quad"};
  assert_int_equal(results_series_set(r, j, 3, t, 2, nm, gr, NULL, x), 0);
  char dir[256];
  tmpdir(dir, sizeof dir, "oom");
  ReportOptions o;
  report_options_default(&o);
  o.svg = 0;
  o.png_scale = 0.5;
  int done = 0;
  for (long k = 1; k < 200 && !done; k++) {
    HlError err;
    hl_alloc_fail_at(k);
    int st = report_write(r, &o, dir, &err);
    hl_alloc_fail_at(0);
    if (st == HL_OK) done = 1;
    else assert_int_equal(st, HL_ERR_NOMEM);
  }
  assert_true(done);
  rm_rf(dir);
  results_free(r);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_report_condition_order_by_gravity),
      cmocka_unit_test(test_report_table1_markdown_and_csv),
      cmocka_unit_test(test_report_table2_rows_per_quantity),
      cmocka_unit_test(test_report_prescription_and_quadriceps),
      cmocka_unit_test(test_report_jobs_table_shows_failures),
      cmocka_unit_test(test_report_figures_skip_absent_groups_and_survive_odd_data),
      cmocka_unit_test(test_report_mesh_figure),
      cmocka_unit_test(test_report_write_creates_nested_dir_and_refuses_a_file),
      cmocka_unit_test(test_report_write_survives_allocation_failures),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
