/* test_lang_units.c: the unit table (every unit converts), dimensions, and unit errors. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_lang_util.h"
#include "units_table.h"

static const struct {
  const char *name;
  double factor;
  int e[7];
  int flags;
} table[] = {
#define ROW(id, name, factor, m, kg, s, A, K, mol, cd, flags) {name, factor, {m, kg, s, A, K, mol, cd}, flags},
    LANG_UNITS(ROW)
#undef ROW
};

/* Every unit: `2 U` is 2*factor in SI with the table's dimension, and `in U` gives it back. */
static void test_units_every_unit_converts(void **state) {
  (void)state;
  for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
    char src[256];
    snprintf(src, sizeof src, "let v = 2 %s\nlet back = v in %s\nlet ok = back == 2 %s\n", table[i].name, table[i].name, table[i].name);
    Diags g;
    LangStudy *s;
    LangStatus st = tl_load(src, &g, &s, 0);
    if (st != LANG_OK) fprintf(stderr, "unit %s: %s", table[i].name, g.text);
    assert_int_equal(st, LANG_OK);
    const HlPVal *v = tl_global(lang_study_plan(s), "v");
    assert_non_null(v);
    assert_int_equal(v->kind, HL_PV_NUM);
    assert_true(fabs(v->num - 2 * table[i].factor) <= 1e-12 * fabs(2 * table[i].factor));
    for (int k = 0; k < 7; k++) assert_int_equal(v->dim.e[k], table[i].e[k]);
    assert_string_equal(v->unit, table[i].name);
    const HlPVal *ok = tl_global(lang_study_plan(s), "ok");
    assert_true(ok && ok->kind == HL_PV_BOOL && ok->boolean);
    lang_study_free(s);
  }
}

static void test_units_compound_and_conversion(void **state) {
  (void)state;
  Diags g;
  LangStudy *s;
  const char *src =
      "let p = 60 N/cm^2\n"
      "let bw = 79.9 kg * 1 g0\n"
      "let v = 2 m / 0.5 s in km/h\n"
      "let a = 90 deg\n"
      "let frac = 3.37 %\n"
      "let spec = 100 N*m / 2 kg in N*m/kg\n"
      "let acc = 9.81 m/s^2\n"
      "let rate = 100 s^-1\n"
      "let area = (2 m)^2\n"
      "let root = sqrt(4 m^2)\n"
      "let mixed = 1 km + 1 m\n";
  assert_int_equal(tl_load(src, &g, &s, 0), LANG_OK);
  const HlPlan *p = lang_study_plan(s);
  assert_true(fabs(tl_num(p, "p") - 600000.0) < 1e-6);
  assert_true(fabs(tl_num(p, "bw") - 79.9 * 9.80665) < 1e-9);
  assert_true(fabs(tl_num(p, "v") - 4.0) < 1e-12); /* SI inside; shown in km/h */
  assert_string_equal(tl_global(p, "v")->unit, "km/h");
  assert_true(fabs(tl_global(p, "v")->num / tl_global(p, "v")->unit_factor - 14.4) < 1e-12);
  assert_true(fabs(tl_num(p, "a") - M_PI / 2) < 1e-15);
  assert_string_equal(tl_global(p, "a")->unit, "deg"); /* an angle remembers its unit */
  assert_true(fabs(tl_num(p, "frac") - 0.0337) < 1e-15);
  assert_true(fabs(tl_num(p, "spec") - 50.0) < 1e-12);
  assert_int_equal(tl_global(p, "spec")->dim.e[0], 2);
  assert_int_equal(tl_global(p, "spec")->dim.e[2], -2);
  assert_true(fabs(tl_num(p, "rate") - 100) < 1e-12);
  assert_int_equal(tl_global(p, "rate")->dim.e[2], -1);
  assert_int_equal(tl_global(p, "area")->dim.e[0], 2);
  assert_true(fabs(tl_num(p, "root") - 2) < 1e-15);
  assert_int_equal(tl_global(p, "root")->dim.e[0], 1);
  assert_true(fabs(tl_num(p, "mixed") - 1001) < 1e-9);
  lang_study_free(s);
}

static void expect_error(const char *src, const char *first) {
  Diags g;
  assert_int_equal(tl_load(src, &g, NULL, 0), LANG_EUSER);
  if (strcmp(g.first, first)) fprintf(stderr, "got:      %s\nexpected: %s\n", g.first, first);
  assert_string_equal(g.first, first);
}

static void test_units_dimension_errors(void **state) {
  (void)state;
  expect_error("let x = 1 m + 1 N\n", "1:13: cannot add a length (m) and a force (N)");
  expect_error("let x = 1 kg - 2 s\n", "1:14: cannot subtract a time (s) from a mass (kg)");
  expect_error("let x = 1 kg < 1 m\n", "1:14: cannot compare a mass (kg) and a length (m)");
  expect_error("let x = 1 m + 2\n", "1:13: cannot add a length (m) and a plain number");
  expect_error("let x = 1 m in s\n", "1:13: cannot convert a length (m) to a time (s)");
  expect_error("let x = 2 ^ (1 m)\n", "1:11: an exponent must be a plain number, found a length (m)");
  expect_error("let x = 5 furlong\n", "1:11: unknown unit 'furlong'");
  expect_error("let x = sqrt(2 m)\n", "1:14: sqrt of a length (m) has no unit");
  expect_error("subject P { mass = 79.9 }\n", "1:20: 'mass' must be a mass (kg), found a plain number (write its unit, e.g. kg)");
  expect_error("subject P { mass = 1.8 m }\n", "1:20: 'mass' must be a mass (kg), found a length (m)");
  expect_error("condition c { gravity = 1 N }\n", "1:25: 'gravity' must be an acceleration (m/s^2), found a force (N)");
  expect_error("let f = vertical_force(on = \"pelvis\", size = 60 kg)\n",
               "1:39: vertical_force: 'size' must be a force (N), found a mass (kg)");
  expect_error("let f = vertical_force(on = \"pelvis\", size = 600)\n",
               "1:39: vertical_force: 'size' must be a force (N), found a plain number (write its unit, e.g. N)");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_units_every_unit_converts),
      cmocka_unit_test(test_units_compound_and_conversion),
      cmocka_unit_test(test_units_dimension_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
