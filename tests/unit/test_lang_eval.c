/* test_lang_eval.c: bindings, functions and closures, control, lists, records, strings,
 * immutability, error recovery during evaluation, limits. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_lang_util.h"

static LangStudy *ok(const char *src) {
  Diags g;
  LangStudy *s;
  LangStatus st = tl_load(src, &g, &s, 0);
  if (st != LANG_OK) fprintf(stderr, "%s", g.text);
  assert_int_equal(st, LANG_OK);
  return s;
}

static void expect_first(const char *src, const char *first) {
  Diags g;
  assert_int_equal(tl_load(src, &g, NULL, 0), LANG_EUSER);
  if (strcmp(g.first, first)) fprintf(stderr, "got:  %s\nwant: %s\n", g.first, first);
  assert_string_equal(g.first, first);
}

static const char *str_of(const HlPlan *p, const char *name) {
  const HlPVal *v = tl_global(p, name);
  assert_non_null(v);
  assert_int_equal(v->kind, HL_PV_STR);
  return v->str;
}

static void test_eval_bindings_functions_closures(void **state) {
  (void)state;
  LangStudy *s = ok(
      "let levels = [0.17, 0.25, 0.37, 0.50, 1.00]\n"
      "fn square(x) = x * x\n"
      "let twice = fn(f, x) => f(f(x))\n"
      "let sixteen = twice(square, 2)\n"
      "fn adder(n) = fn(x) => x + n\n"
      "let add3 = adder(3)\n"
      "let seven = add3(4)\n"
      "fn fact(n) = if n <= 1 then 1 else n * fact(n - 1)\n"
      "let f10 = fact(10)\n"
      "fn scaled(x, by = 2) = x * by\n"
      "let d1 = scaled(5)\n"
      "let d2 = scaled(by = 10, x = 5)\n"
      "let bw = 79.9 kg * 1 g0\n"
      "let big = if bw > 500 N then \"heavy\" else \"light\"\n"
      "let sq = [x * x for x in levels if x < 0.5]\n"
      "let n = len(levels)\n"
      "let m = map(square, [1, 2, 3])\n"
      "let evens = filter(fn(x) => x / 2 == floor(x / 2), range(10))\n"
      "let total = sum([1 N, 2 N, 3 N])\n"
      "let hi = max(levels)\n"
      "let lo = min(3 m, 2 m, 5 m)\n"
      "let both = true and not false or false\n");
  const HlPlan *p = lang_study_plan(s);
  assert_true(tl_num(p, "sixteen") == 16);
  assert_true(tl_num(p, "seven") == 7);
  assert_true(tl_num(p, "f10") == 3628800);
  assert_true(tl_num(p, "d1") == 10 && tl_num(p, "d2") == 50);
  assert_string_equal(str_of(p, "big"), "heavy");
  const HlPVal *sq = tl_global(p, "sq");
  assert_int_equal(sq->n, 3);
  assert_true(fabs(sq->items[2].num - 0.37 * 0.37) < 1e-15);
  assert_true(tl_num(p, "n") == 5);
  assert_int_equal(tl_global(p, "m")->n, 3);
  assert_true(tl_global(p, "m")->items[2].num == 9);
  assert_int_equal(tl_global(p, "evens")->n, 5);
  assert_true(tl_num(p, "total") == 6);
  assert_int_equal(tl_global(p, "total")->dim.e[1], 1);
  assert_true(tl_num(p, "hi") == 1);
  assert_true(tl_num(p, "lo") == 2);
  assert_true(tl_global(p, "both")->boolean);
  lang_study_free(s);
}

static void test_eval_strings_records_lists(void **state) {
  (void)state;
  LangStudy *s = ok(
      "let g = 0.17\n"
      "let name = \"hop_{g}g_{1 + 1}\"\n"
      "let braces = \"a\\{b\\}c\"\n"
      "let withunit = \"{79.9 kg}\"\n"
      "let nested = \"x{\"[{1}]\"}y\"\n"
      "let r = {mass = 79.9 kg, height = 1.82 m}\n"
      "let h = r.height\n"
      "let inner = {a = {b = {c = 5}}}\n"
      "let c = inner.a.b.c\n"
      "let byname = r[\"mass\"]\n"
      "let joined = join([\"a\", \"b\", \"c\"], \"-\")\n"
      "let ks = join(keys(r), \",\")\n"
      "let hasm = has(r, \"mass\")\n"
      "let cat = concat([1, 2], [3])\n"
      "let plus = [1] + [2, 3]\n"
      "let s2 = \"ab\" + \"cd\"\n"
      "let first = [10, 20, 30][0]\n"
      "let text = str([1, \"x\", true])\n"
      "let b = basename(\"data/hop_1.mot\")\n"
      "let d = dirname(\"data/hop_1.mot\")\n"
      "let pj = path_join(\"data\", \"x\", \"y.mot\")\n"
      "let ulen = len(\"h\xc3\xa9\")\n");
  const HlPlan *p = lang_study_plan(s);
  assert_string_equal(str_of(p, "name"), "hop_0.17g_2");
  assert_string_equal(str_of(p, "braces"), "a{b}c");
  assert_string_equal(str_of(p, "withunit"), "79.9 kg");
  assert_string_equal(str_of(p, "nested"), "x[1]y");
  assert_true(tl_num(p, "h") == 1.82);
  assert_true(tl_num(p, "c") == 5);
  assert_true(tl_num(p, "byname") == 79.9);
  assert_string_equal(str_of(p, "joined"), "a-b-c");
  assert_string_equal(str_of(p, "ks"), "mass,height");
  assert_true(tl_global(p, "hasm")->boolean);
  assert_int_equal(tl_global(p, "cat")->n, 3);
  assert_int_equal(tl_global(p, "plus")->n, 3);
  assert_string_equal(str_of(p, "s2"), "abcd");
  assert_true(tl_num(p, "first") == 10);
  assert_string_equal(str_of(p, "text"), "[1, \"x\", true]");
  assert_string_equal(str_of(p, "b"), "hop_1.mot");
  assert_string_equal(str_of(p, "d"), "data");
  assert_string_equal(str_of(p, "pj"), "data/x/y.mot");
  assert_true(tl_num(p, "ulen") == 2);
  lang_study_free(s);
}

static void test_eval_for_generates_declarations(void **state) {
  (void)state;
  LangStudy *s = ok(
      "subject P01 { mass = 80 kg }\n"
      "for g in [0.17, 0.5, 1] {\n"
      "  let support = (1 - g) * P01.mass * 1 g0\n"
      "  condition \"{g} g\" {\n"
      "    gravity = 1 g0\n"
      "    support = vertical_force(on = \"pelvis\", size = support)\n"
      "  }\n"
      "}\n");
  const HlPlan *p = lang_study_plan(s);
  assert_int_equal(p->nconditions, 3);
  assert_string_equal(p->conditions[0].name, "0.17 g");
  assert_string_equal(p->conditions[2].name, "1 g");
  assert_true(fabs(p->conditions[0].support.force - 0.83 * 80 * 9.80665) < 1e-9);
  assert_true(p->conditions[2].support.force == 0);
  assert_string_equal(p->conditions[1].support.body, "pelvis");
  lang_study_free(s);
}

static void test_eval_errors(void **state) {
  (void)state;
  expect_first("let a = 1\nlet a = 2\n", "2:5: 'a' is already defined (line 1); bindings cannot be changed");
  expect_first("let a = b\n", "1:9: unknown name 'b'");
  expect_first("let a = s\n", "1:9: unknown name 's' ('s' is a unit: write it right after a number, as in 1 s)");
  expect_first("subject P { mass = 1 kg\n mass = 2 kg }\n", "2:2: field 'mass' is set twice (first at line 1)");
  expect_first("let x = [1, 2][2]\n", "1:16: index 2 out of range (the list has 2 items; the first is [0])");
  expect_first("let x = [1, 2][0.5]\n", "1:16: an index must be a whole number, found 0.5");
  expect_first("let x = 1 / 0\n", "1:11: division by zero");
  expect_first("let x = 1\nlet y = x(2)\n", "2:9: cannot call a plain number");
  expect_first("fn f(x) = x\nlet y = f(1, 2)\n", "2:9: 'f' takes 1 argument, 2 given");
  expect_first("fn f(x) = x\nlet y = f(z = 2)\n", "2:11: 'f' has no parameter 'z'");
  expect_first("fn f(x) = x\nlet y = f()\n", "2:9: missing argument 'x' in call to 'f'");
  expect_first("let r = {a = 1}\nlet y = r.b\n", "2:11: record has no field 'b' (fields: a)");
  expect_first("let y = if 1 then 2 else 3\n", "1:12: expected a boolean (true or false) after 'if', found a plain number");
  expect_first("for x in 5 {\n}\n", "1:10: expected a list after 'in', found a plain number");
  expect_first("let y = \"a\" + 1\n", "1:13: cannot apply '+' to a string and a plain number");
  expect_first("fn f(x) = f(x) + 1\nlet y = f(1)\n", "1:11: call depth limit (200) exceeded (unbounded recursion?)");
  Diags g;
  assert_int_equal(tl_load("fn f(n) = if n == 0 then 1 else f(n - 1) + f(n - 1)\nlet y = f(60)\n", &g, NULL, 0), LANG_EUSER);
  assert_int_equal(g.count, 1);
  assert_non_null(strstr(g.first, ": evaluation step limit (5000000) exceeded"));
  expect_first("let r = range(100000000)\n", "1:9: range too large (100000000 items; limit 1000000)");
  expect_first("fn d(s, n) = if n == 0 then s else d(\"{s}{s}\", n - 1)\nlet x = d(\"ab\", 40)\n",
               "1:38: string too long (limit 16777216 bytes)");
  expect_first("let x = assert(1 == 2, \"one is two\")\n", "1:9: assertion failed: one is two");
  /* a failing binding does not cascade: the second error is independent */
  assert_int_equal(tl_load("let a = 1 m + 1 N\nlet b = a * 2\nlet c = nope\n", &g, NULL, 0), LANG_EUSER);
  assert_int_equal(g.count, 2);
  assert_non_null(strstr(g.text, "t.study:3:9: error: unknown name 'nope'"));
}

static void test_eval_deterministic_output(void **state) {
  (void)state;
  const char *src = "let xs = [x * 1 m for x in range(50)]\nsubject A { mass = 70 kg }\nlet r = {b = 2, a = 1}\n";
  Diags g;
  LangStudy *s1, *s2;
  assert_int_equal(tl_load(src, &g, &s1, 0), LANG_OK);
  assert_int_equal(tl_load(src, &g, &s2, 0), LANG_OK);
  char *j1 = plan_json(lang_study_plan(s1), NULL), *j2 = plan_json(lang_study_plan(s2), NULL);
  assert_non_null(j1);
  assert_string_equal(j1, j2);
  assert_non_null(strstr(j1, "\"r\": {\"b\": 2, \"a\": 1}")); /* definition order kept */
  hl_free(j1);
  hl_free(j2);
  lang_study_free(s1);
  lang_study_free(s2);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_eval_bindings_functions_closures),
      cmocka_unit_test(test_eval_strings_records_lists),
      cmocka_unit_test(test_eval_for_generates_declarations),
      cmocka_unit_test(test_eval_errors),
      cmocka_unit_test(test_eval_deterministic_output),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
