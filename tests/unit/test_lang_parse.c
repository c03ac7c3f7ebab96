/* test_lang_parse.c: parser error recovery (several errors per file), opener naming, limits. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_lang_util.h"

static void expect_first(const char *src, const char *first) {
  Diags g;
  assert_int_equal(tl_load(src, &g, NULL, 0), LANG_EUSER);
  if (strcmp(g.first, first)) fprintf(stderr, "got:  %s\nwant: %s\n", g.first, first);
  assert_string_equal(g.first, first);
}

static void test_parse_several_errors_per_file(void **state) {
  (void)state;
  const char *src =
      "let a = )\n"                       /* 1 */
      "subject P01 {\n"                   /* 2 */
      "  mass 79.9 kg\n"                  /* 3 */
      "  height = 1.82 m\n"               /* 4 */
      "  model = = 2\n"                   /* 5 */
      "}\n"                               /* 6 */
      "let ok = 1\n"                      /* 7 */
      "fn (x) = x\n"                      /* 8 */
      "problem p {\n"                     /* 9 */
      "  mesh = 50\n";                    /* 10: unclosed */
  Diags g;
  assert_int_equal(tl_load(src, &g, NULL, 0), LANG_EUSER);
  assert_int_equal(g.count, 5);
  assert_non_null(strstr(g.text, "t.study:1:9: error: expected an expression, found ')'\n    let a = )\n            ^\n"));
  assert_non_null(strstr(g.text, "t.study:3:8: error: expected '=' after the field name 'mass', found number '79.9'"));
  assert_non_null(strstr(g.text, "t.study:5:11: error: expected an expression, found '='"));
  assert_non_null(strstr(g.text, "t.study:8:4: error: expected a function name after 'fn', found '('"));
  assert_non_null(strstr(g.text, "t.study:11:1: error: expected '}' (to close 'problem' at line 9), found end of file"));
}

static void test_parse_openers_are_named(void **state) {
  (void)state;
  expect_first("let x = f(1, 2\nlet y = 3\n", "2:1: expected ')' (to close '(' at line 1), found 'let'");
  expect_first("let x = [1, 2\n", "2:1: expected ']' (to close '[' at line 1), found end of file");
  expect_first("for g in [1] {\n  let a = 1\n", "3:1: expected '}' (to close 'for' at line 1), found end of file");
  expect_first("let r = {a = 1\n", "2:1: expected '}' (to close '{' at line 1), found end of file");
  expect_first("}\n", "1:1: unmatched '}'");
  expect_first("problem tracking extends {\n}\n", "1:26: expected the name of the block to extend after 'extends', found '{'");
  expect_first("subject {\n}\n", "1:9: expected a name or a string naming the 'subject', found '{'");
  expect_first("let x = if true then 1\n", "1:23: expected 'else' ('if' expressions need both 'then' and 'else'), found end of line");
  expect_first("let x = 1 < 2 < 3\n", "1:15: comparisons do not chain; write (a < b) and (b < c)");
  expect_first("let s = \"a{}b\"\n", "1:11: empty interpolation '{}' in string (write \\{ for a brace)");
  expect_first("let s = \"a\\qb\"\n", "1:11: unknown escape '\\q' in string (use \\n \\t \\\\ \\\" \\{ \\})");
  expect_first("let x = f(a = 1, 2)\n", "1:18: positional argument after a named argument");
  expect_first("import \"x\" as\n", "1:14: expected a name after 'as', found end of line");
}

static void test_parse_deep_nesting_is_an_error(void **state) {
  (void)state;
  size_t n = 100000;
  char *src = malloc(2 * n + 32);
  assert_non_null(src);
  strcpy(src, "let x = ");
  size_t k = strlen(src);
  for (size_t i = 0; i < n; i++) src[k++] = '(';
  src[k++] = '1';
  for (size_t i = 0; i < n; i++) src[k++] = ')';
  src[k++] = '\n';
  src[k] = '\0';
  expect_first(src, "1:209: expression nested too deeply (limit 200)");
  k = strlen("let x = ");
  for (size_t i = 0; i < n; i++) src[k++] = '-';
  strcpy(src + k, "1\n");
  expect_first(src, "1:209: expression nested too deeply (limit 200)"); /* the 201st '-' */
  /* a long left-deep chain is parsed and evaluated without recursion */
  k = strlen("let x = ");
  for (size_t i = 0; i < n; i++) {
    src[k++] = '1';
    src[k++] = '+';
  }
  strcpy(src + k, "1\n");
  Diags g;
  LangStudy *s;
  assert_int_equal(tl_load(src, &g, &s, 0), LANG_OK);
  assert_true(tl_num(lang_study_plan(s), "x") == (double)n + 1);
  lang_study_free(s);
  /* a long postfix chain (a.b.b.b...) is an error at the evaluation depth limit */
  strcpy(src, "let a = {b = 1}\nlet x = a");
  k = strlen(src);
  for (size_t i = 0; i < 5000; i++) {
    src[k++] = '.';
    src[k++] = 'b';
  }
  strcpy(src + k, "\n");
  expect_first(src, "2:9: nesting too deep (limit 1000)");
  free(src);
  (void)0;
}

static void test_parse_too_many_errors_stops(void **state) {
  (void)state;
  char src[4000] = "";
  for (int i = 0; i < 60; i++) strcat(src, "let = 1\n");
  Diags g;
  assert_int_equal(tl_load(src, &g, NULL, 0), LANG_EUSER);
  assert_int_equal(g.count, 21);
  assert_non_null(strstr(g.text, "error: too many errors (limit 20); stopping\n"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse_several_errors_per_file),
      cmocka_unit_test(test_parse_openers_are_named),
      cmocka_unit_test(test_parse_deep_nesting_is_an_error),
      cmocka_unit_test(test_parse_too_many_errors_stops),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
