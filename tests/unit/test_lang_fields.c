/* test_lang_fields.c: the plan's typed field reader: values, defaults, dimension and kind errors
 * at the field's place, missing and unknown fields. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/plan.h"

static void test_fields_typed_values_defaults_and_errors(void **state) {
  (void)state;
  HlPVal items[3];
  memset(items, 0, sizeof items);
  items[0].kind = HL_PV_NUM; /* tau = 60 s */
  items[0].num = 60;
  items[0].dim.e[HL_DIM_S] = 1;
  items[1].kind = HL_PV_NUM; /* reps = 12 */
  items[1].num = 12;
  items[2].kind = HL_PV_STR; /* model = "wisdom2015" */
  items[2].str = "wisdom2015";
  const char *keys[] = {"tau", "reps", "model"};
  HlLoc locs[] = {{"s.study", 3, 9}, {"s.study", 4, 10}, {"s.study", 5, 11}};
  HlPVal rec = {.kind = HL_PV_REC, .n = 3, .items = items, .keys = keys, .locs = locs};
  HlLoc blk = {"s.study", 2, 1};
  double tau = 0, weeks = 0;
  int reps = 0;
  const char *model = NULL;
  HlDim time = {{0}};
  time.e[HL_DIM_S] = 1;
  PlanField f[] = {
      {.name = "tau", .kind = PLAN_FIELD_NUM, .dim = time, .required = 1, .out = &tau},
      {.name = "reps", .kind = PLAN_FIELD_INT, .lo = 1, .hi = 100, .out = &reps},
      {.name = "model", .kind = PLAN_FIELD_STR, .out = &model},
      {.name = "weeks", .kind = PLAN_FIELD_NUM, .dflt = 12, .out = &weeks},
  };
  HlError e;
  assert_int_equal(plan_read_fields(&rec, blk, "adaptation 'q'", f, 4, &e), HL_OK);
  assert_true(tau == 60 && reps == 12 && weeks == 12);
  assert_string_equal(model, "wisdom2015");
  assert_null(plan_fields_unknown(&rec, f, 4, NULL));
  /* a plain number where a time is wanted: the error is at the field */
  items[0].dim.e[HL_DIM_S] = 0;
  assert_int_equal(plan_read_fields(&rec, blk, "adaptation 'q'", f, 4, &e), HL_ERR_INPUT);
  assert_string_equal(e.msg, "adaptation 'q': 'tau' must be a time (e.g. 60 s), found a plain number");
  assert_int_equal(e.line, 3);
  assert_int_equal(e.col, 9);
  /* out of range; missing and required; unknown */
  items[0].dim.e[HL_DIM_S] = 1;
  items[1].num = 200;
  assert_int_equal(plan_read_fields(&rec, blk, "adaptation 'q'", f, 4, &e), HL_ERR_INPUT);
  assert_string_equal(e.msg, "adaptation 'q': 'reps' must be a whole number in 1..100, got 200");
  f[3].required = 1;
  items[1].num = 12;
  assert_int_equal(plan_read_fields(&rec, blk, "adaptation 'q'", f, 4, &e), HL_ERR_INPUT);
  assert_string_equal(e.msg, "adaptation 'q' needs a field 'weeks' (a plain number)");
  assert_int_equal(e.line, 2);
  const HlLoc *at;
  assert_string_equal(plan_fields_unknown(&rec, f, 2, &at), "model");
  assert_int_equal(at->line, 5);
  char b[64];
  HlDim odd = {{0}};
  odd.e[HL_DIM_M] = 2;
  odd.e[HL_DIM_S] = -1;
  assert_string_equal(plan_dim_name(odd, b, sizeof b), "a quantity in m^2 s^-1");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fields_typed_values_defaults_and_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
