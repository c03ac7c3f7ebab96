/* test_path_cli.c: `hypoload paths` (cli_paths) on oracle case 04's kinematics in degrees:
 * output layout, agreement with OpenSim's MuscleAnalysis, moment-arm files, bad arguments. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/data.h"

int cli_paths(int argc, char **argv);

#define CASE04 "04_rajagopal2015_run_muscle_geometry/"

static void test_path_cli_lengths_and_moment_arms(void **state) {
  (void)state;
  char dir[] = "/tmp/hypoload_paths_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char out[256], arm[256];
  snprintf(out, sizeof out, "%s/run.sto", dir);
  snprintf(arm, sizeof arm, "%s/run_MomentArm_knee_angle_r.sto", dir);
  char *argv[] = {"paths", (char *)oracle_file(CASE04 "model/subject01_RRA_Adjusted.osim"), "--coordinates",
                  (char *)oracle_file(CASE04 "input/cmc_Kinematics_q.sto"), "-o", out, "--moment-arms", "knee_angle_r", NULL};
  assert_int_equal(cli_paths(8, argv), 0);
  DataTable *got = NULL, *ref = NULL, *ga = NULL, *ra = NULL;
  HlError de = {0};
  assert_int_equal(data_table_read(out, NULL, &got, &de), 0);
  assert_int_equal(data_table_read(oracle_file(CASE04 "reference/cmc_MuscleAnalysis_Length.sto"), NULL, &ref, &de), 0);
  assert_int_equal(data_table_read(arm, NULL, &ga, &de), 0);
  assert_int_equal(data_table_read(oracle_file(CASE04 "reference/cmc_MuscleAnalysis_MomentArm_knee_angle_r.sto"), NULL, &ra, &de), 0);
  assert_string_equal(got->title, "Length");
  assert_int_equal(got->ncols, 80);
  assert_int_equal(got->nrows, 47);
  /* straight-line muscles; the kinematics file rounds angles to 1e-8 deg */
  const char *straight[] = {"bflh_r", "soleus_r", "tibant_r", "glmed1_r", "sart_r", "edl_l"};
  double worst = 0, worst_arm = 0;
  for (size_t i = 0; i < sizeof straight / sizeof *straight; i++) {
    long cg = data_table_find(got, straight[i]), cr = data_table_find(ref, straight[i]);
    long ag = data_table_find(ga, straight[i]), ar = data_table_find(ra, straight[i]);
    assert_true(cg >= 0 && cr >= 0 && ag >= 0 && ar >= 0);
    for (size_t r = 0; r < got->nrows; r++) {
      size_t rr = 0; /* the reference row at the same time */
      while (rr < ref->nrows && fabs(ref->time[rr] - got->time[r]) > 1e-7) rr++;
      assert_true(rr < ref->nrows);
      worst = fmax(worst, fabs(data_table_col(got, (size_t)cg)[r] - data_table_col(ref, (size_t)cr)[rr]));
      worst_arm = fmax(worst_arm, fabs(data_table_col(ga, (size_t)ag)[r] - data_table_col(ra, (size_t)ar)[rr]));
    }
  }
  printf("hypoload paths vs MuscleAnalysis (straight-line muscles, 47 frames): length %.2e m, knee moment arm %.2e m\n", worst, worst_arm);
  assert_true(worst < 1e-6 && worst_arm < 1e-6);
  data_table_free(got), data_table_free(ref), data_table_free(ga), data_table_free(ra);
  unlink(out), unlink(arm), rmdir(dir);
}

static void test_path_cli_rejects_bad_arguments(void **state) {
  (void)state;
  char *a1[] = {"paths", NULL};
  assert_int_equal(cli_paths(1, a1), 1);
  char *a2[] = {"paths", (char *)oracle_file(CASE04 "model/subject01_RRA_Adjusted.osim"), "--coordinates", "/nonexistent.mot", NULL};
  assert_int_equal(cli_paths(4, a2), 1);
  char *a3[] = {"paths", (char *)oracle_file(CASE04 "model/subject01_RRA_Adjusted.osim"), "--coordinates",
                (char *)oracle_file(CASE04 "input/cmc_Kinematics_q.sto"), "-o", "/tmp/x.sto", "--moment-arms", "no_such_coord", NULL};
  assert_int_equal(cli_paths(8, a3), 1);
  char *a4[] = {"paths", "/nonexistent/arm26.osim", "--coordinates", (char *)oracle_file(CASE04 "input/cmc_Kinematics_q.sto"), NULL};
  assert_int_equal(cli_paths(4, a4), 1); /* no such model */
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_path_cli_lengths_and_moment_arms),
      cmocka_unit_test(test_path_cli_rejects_bad_arguments),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
