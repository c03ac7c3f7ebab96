/* test_trials.c: plan trials -> data trials on tests/trials/hops.study (gen_trials.sh): the
 * references a problem tracks (angles in rad, GRF and support in BW), the crop window, the
 * per-trial states and the written outputs. */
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

#include "hypoload/lang.h"
#include "hypoload/trials.h"

static const HlPlan *load(LangStudy **s, const char *path) {
  assert_int_equal(lang_load_file(path, NULL, s), LANG_OK);
  return lang_study_plan(*s);
}

static void test_hops_study_references(void **state) {
  (void)state;
  LangStudy *ls;
  const HlPlan *p = load(&ls, "tests/trials/hops.study");
  TrialsSet *s;
  assert_int_equal(trials_load(p, -1, &s), HL_OK);
  assert_int_equal(s->n, 4);
  assert_int_equal(s->nloaded, 3);
  assert_int_equal(s->nmissing, 1);
  assert_int_equal(s->nfailed, 0);
  const TrialsEntry *e = NULL;
  for (size_t i = 0; i < s->n; i++)
    if (!strcmp(s->e[i].trial->name, "hop_earth_01")) e = &s->e[i];
  assert_non_null(e);
  assert_int_equal(e->state, TRIALS_LOADED);
  const DataTrial *t = e->data;
  assert_true(fabs(t->body_weight - 70 * 9.81) < 1e-9);
  /* angles in rad: hip = 20 + 10 sin(2 pi 2.2 (t - 0.17)) deg, filtered at 6 Hz (2.2 Hz passes
   * with gain > 0.97) */
  long hip = data_reference_find(t->angles, "hip_flexion_r");
  assert_true(hip >= 0);
  double d[3], tm = 0.4;
  data_reference_eval(t->angles, (size_t)hip, tm, 2, d);
  double want = (20 + 10 * sin(2 * M_PI * 2.2 * (tm - 0.17))) * M_PI / 180;
  assert_true(fabs(d[0] - want) < 0.01);
  double wantd = 10 * 2 * M_PI * 2.2 * cos(2 * M_PI * 2.2 * (tm - 0.17)) * M_PI / 180;
  assert_true(fabs(d[1] - wantd) < 0.15 * fabs(wantd) + 0.05);
  /* GRF in BW: the peak of 2100 N is 3.06 BW before filtering */
  long fy = data_reference_find(t->grf, "ground_force_vy");
  assert_true(fy >= 0 && !strcmp(t->grf->units[fy], "BW"));
  double peak = 0;
  for (double x = t->summary.analysis0; x < t->summary.analysis1; x += 0.002) {
    data_reference_eval(t->grf, (size_t)fy, x, 0, d);
    if (d[0] > peak) peak = d[0];
  }
  assert_true(peak > 2.4 && peak < 3.1);
  /* the support column, zero at 1 g */
  assert_non_null(t->support);
  assert_string_equal(e->support_column, "bwss_force_vy");
  data_reference_eval(t->support, 0, 0.3, 0, d);
  assert_true(fabs(d[0]) < 1e-9);
  /* the crop: 0.15 s before the first touchdown (~0.17 s + threshold delay), to the second */
  assert_true(fabs(t->summary.window0 - (t->summary.analysis0 - 0.15)) < 1e-9);
  assert_true(t->summary.analysis0 > 0.15 && t->summary.analysis0 < 0.2);
  assert_true(fabs(t->summary.analysis1 - t->summary.analysis0 - 1 / 2.2) < 0.02);
  /* the moon trials carry the 560 N load cell as 560 / 686.7 BW */
  for (size_t i = 0; i < s->n; i++)
    if (!strcmp(s->e[i].trial->name, "hop_moon_01")) {
      data_reference_eval(s->e[i].data->support, 0, 0.5, 0, d);
      assert_true(fabs(d[0] - 560 / (70 * 9.81)) < 1e-6);
    }
  /* the missing trial names the study line of its declaration */
  for (size_t i = 0; i < s->n; i++)
    if (s->e[i].state == TRIALS_MISSING) {
      char text[2 * HL_ERROR_MSG_MAX];
      hl_error_format(&s->e[i].err, text, sizeof text);
      assert_non_null(strstr(text, "hops.study:22:"));
    }
  /* outputs */
  char dir[] = "/tmp/hl_trials_XXXXXX";
  assert_non_null(mkdtemp(dir));
  HlError de;
  assert_int_equal(trials_write(s, dir, 0.01, &de), HL_OK);
  char path[256];
  snprintf(path, sizeof path, "%s/hop_earth_01_references.sto", dir);
  DataTable *r = NULL;
  assert_int_equal(data_table_read(path, NULL, &r, &de), HL_OK);
  assert_true(data_table_find(r, "angles.hip_flexion_r") >= 0 && data_table_find(r, "support.support_force") >= 0);
  assert_true(fabs(r->time[0] - t->summary.window0) < 1e-9);
  data_table_free(r);
  snprintf(path, sizeof path, "%s/trials_summary.txt", dir);
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  char buf[4096];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  buf[n] = 0;
  fclose(f);
  assert_non_null(strstr(buf, "earth\tloaded\thop_earth_01: "));
  assert_non_null(strstr(buf, "mars\tmissing\t"));
  const char *files[] = {"hop_moon_01", "hop_moon_02", "hop_earth_01"};
  for (int k = 0; k < 3; k++) {
    snprintf(path, sizeof path, "%s/%s_references.sto", dir, files[k]);
    unlink(path);
    snprintf(path, sizeof path, "%s/%s_summary.txt", dir, files[k]);
    unlink(path);
  }
  snprintf(path, sizeof path, "%s/trials_summary.txt", dir);
  unlink(path);
  rmdir(dir);
  trials_free(s);
  lang_study_free(ls);
}

static void test_no_subject_keeps_newtons(void **state) {
  (void)state;
  static const char text[] =
      "condition \"c\" {\n  gravity = 1 g0\n"
      "  trials = motion_files(\"tests/trials/data/hop_earth_*.mot\", grf = \"tests/trials/data/hop_earth_*_grf.mot\",\n"
      "                        crop = touchdown_to_touchdown(before = 0.15 s))\n}\n";
  LangStudy *ls;
  assert_int_equal(lang_load_buffer("mem.study", text, sizeof text - 1, NULL, &ls), LANG_OK);
  const HlPlan *p = lang_study_plan(ls);
  DataTrialSpec spec;
  HlError de;
  assert_int_equal(p->ntrials, 1);
  assert_int_equal(trials_spec(p, 0, -1, &spec, &de), HL_OK);
  assert_int_equal(spec.pipeline.kind, DATA_PIPE_COWBURN2024);
  assert_int_equal(spec.pipeline.normalise_forces, 0);
  assert_true(spec.crop.kind == DATA_CROP_TD_TO_TD && spec.crop.before == 0.15);
  assert_string_equal(spec.foot, "right");
  TrialsSet *s;
  assert_int_equal(trials_load(p, -1, &s), HL_OK);
  assert_int_equal(s->e[0].state, TRIALS_LOADED);
  long fy = data_reference_find(s->e[0].data->grf, "ground_force_vy");
  assert_string_equal(s->e[0].data->grf->units[fy], "N");
  trials_free(s);
  lang_study_free(ls);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hops_study_references),
      cmocka_unit_test(test_no_subject_keeps_newtons),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
