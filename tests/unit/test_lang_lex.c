/* test_lang_lex.c: lexer tokens, newline rules and error tokens; hostile input. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lang_impl.h"
#include "test_lang_util.h"

static int lex_all(const char *src, size_t len, TokType *out, int max, Arena *a) {
  SrcFile *f = src_from_buffer(a, "t.study", src, len);
  Interner in;
  assert_true(intern_init(&in, a));
  Lexer lx;
  lex_init(&lx, f, &in, a, 0, (uint32_t)f->len);
  int n = 0;
  for (;;) {
    Token t = lex_next(&lx);
    if (n < max) out[n] = t.type;
    n++;
    if (t.type == TOK_EOF) break;
  }
  return n;
}

static void test_lex_tokens_and_newlines(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  TokType t[64];
  const char *src = "let x = f(1,\n 2) # comment\n\n\nsubject P { mass = 79.9 kg }\n";
  int n = lex_all(src, strlen(src), t, 64, &a);
  TokType want[] = {TOK_LET, TOK_NAME, TOK_ASSIGN, TOK_NAME, TOK_LPAREN, TOK_NUMBER, TOK_COMMA, TOK_NUMBER,
                    TOK_RPAREN, TOK_NEWLINE, TOK_SUBJECT, TOK_NAME, TOK_LBRACE, TOK_NAME, TOK_ASSIGN,
                    TOK_NUMBER, TOK_NAME, TOK_RBRACE, TOK_NEWLINE, TOK_EOF};
  assert_int_equal(n, (int)(sizeof want / sizeof want[0]));
  for (int i = 0; i < n; i++) assert_int_equal(t[i], want[i]);
  const char *ops = "== != <= >= < > => = + - * / ^ % . : [ ]";
  n = lex_all(ops, strlen(ops), t, 64, &a);
  TokType w2[] = {TOK_EQ, TOK_NE, TOK_LE, TOK_GE, TOK_LT, TOK_GT, TOK_ARROW, TOK_ASSIGN, TOK_PLUS, TOK_MINUS,
                  TOK_STAR, TOK_SLASH, TOK_CARET, TOK_PERCENT, TOK_DOT, TOK_COLON, TOK_LBRACKET, TOK_RBRACKET,
                  TOK_NEWLINE, TOK_EOF};
  assert_int_equal(n, (int)(sizeof w2 / sizeof w2[0]));
  for (int i = 0; i < n; i++) assert_int_equal(t[i], w2[i]);
  arena_free(&a);
}

static void expect_first(const char *src, size_t len, const char *first) {
  Diags g;
  memset(&g, 0, sizeof g);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = &g;
  LangStudy *s;
  LangStatus st = lang_load_buffer("t.study", src, len, &o, &s);
  assert_int_equal(st, LANG_EUSER);
  if (strcmp(g.first, first)) fprintf(stderr, "got %s\nwant %s\n", g.first, first);
  assert_string_equal(g.first, first);
}

static void test_lex_error_tokens(void **state) {
  (void)state;
  expect_first("let x = 1\0\nlet y = 2\n", 20, "1:10: unexpected NUL byte");
  expect_first("let s = \"ab\xff\"\n", 14, "1:12: invalid UTF-8 byte 0xff");
  expect_first("# caf\xc3\x28 comment\nlet a = b\n", 27, "1:6: invalid UTF-8 byte 0xc3");
  expect_first("let s = \"abc\nlet t = 1\n", 22, "1:9: unterminated string");
  expect_first("let x = 3 $ 4\n", 14, "1:11: unexpected character '$'");
  expect_first("let x = 1e\n", 11, "1:9: invalid number '1e' (the exponent needs digits, e.g. 1e5)");
  expect_first("let x = \xc3\xa9\n", 11, "1:9: unexpected character '\xc3\xa9'");
  expect_first("let \xce\xb1 = 1 m + 1 N\n", 20, "1:5: unexpected character '\xce\xb1'");
  /* one error for a run of bad bytes, and the follow-on error of the statement is suppressed */
  Diags g;
  memset(&g, 0, sizeof g);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = &g;
  LangStudy *s;
  const char bad[] = "let x = \xff\xfe\xfd 1\nlet y = )\n";
  assert_int_equal(lang_load_buffer("t.study", bad, sizeof bad - 1, &o, &s), LANG_EUSER);
  assert_int_equal(g.count, 2);
  assert_non_null(strstr(g.text, "t.study:2:9: error: expected an expression, found ')'"));
}

/* A 10 MB line: one long name, one long comment, one long string; no crash, errors quoted
 * through a window. */
static void test_lex_ten_megabyte_lines(void **state) {
  (void)state;
  size_t n = 10u << 20;
  char *buf = malloc(n + 64);
  assert_non_null(buf);
  memcpy(buf, "let x = ", 8);
  memset(buf + 8, 'a', n);
  memcpy(buf + 8 + n, " + 1 m\n", 7);
  Diags g;
  memset(&g, 0, sizeof g);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = &g;
  LangStudy *s;
  assert_int_equal(lang_load_buffer("t.study", buf, n + 15, &o, &s), LANG_EUSER);
  assert_int_equal(g.count, 1);
  assert_true(strlen(g.text) < 2000); /* the quoted line is a window, not 10 MB */
  buf[0] = '#';
  buf[n + 14] = '\n';
  assert_int_equal(lang_load_buffer("t.study", buf, n + 15, &o, &s), LANG_OK);
  s = lang_study_free(s);
  memcpy(buf, "let x = \"", 9);
  memcpy(buf + 8 + n, "\"\n", 2);
  assert_int_equal(lang_load_buffer("t.study", buf, n + 10, &o, &s), LANG_OK);
  s = lang_study_free(s);
  free(buf);
}

static void test_lex_bom_empty_and_crlf(void **state) {
  (void)state;
  Diags g;
  LangStudy *s;
  assert_int_equal(tl_load("", &g, &s, 0), LANG_OK);
  assert_int_equal(lang_study_plan(s)->njobs, 0);
  s = lang_study_free(s);
  assert_int_equal(tl_load("\xEF\xBB\xBFlet a = 1\r\nlet b = a + 1\r\n", &g, &s, 0), LANG_OK);
  assert_true(tl_num(lang_study_plan(s), "b") == 2);
  s = lang_study_free(s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lex_tokens_and_newlines),
      cmocka_unit_test(test_lex_error_tokens),
      cmocka_unit_test(test_lex_ten_megabyte_lines),
      cmocka_unit_test(test_lex_bom_empty_and_crlf),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
