/* test_term.c: term_safe replaces every control character (C0, DEL, UTF-8 C1) by '?', keeps
 * other text (UTF-8 included) and cuts to the buffer; term_name gives several safe names at once;
 * term_fputs writes multi-line text by the same rule, newlines and tabs kept. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/term.h"

static void replaces_controls(void **state) {
  (void)state;
  char b[64];
  assert_string_equal(term_safe("plain 0.17 g", b, sizeof b), "plain 0.17 g");
  assert_string_equal(term_safe("a\033[31mred\n\r\t\x7f", b, sizeof b), "a?[31mred????");
  assert_string_equal(term_safe("\xc2\x9b" "2J", b, sizeof b), "?2J");    /* C1 CSI, UTF-8 */
  assert_string_equal(term_safe("±1 SD → ok", b, sizeof b), "±1 SD → ok"); /* other UTF-8 kept */
}

static void cuts_to_the_buffer(void **state) {
  (void)state;
  char b[4];
  assert_string_equal(term_safe("abcdef", b, sizeof b), "abc");
  assert_string_equal(term_safe("", b, sizeof b), "");
}

static void names_at_once(void **state) {
  (void)state;
  TermNames tn = {0};
  const char *a = term_name(&tn, "a\033[1m"), *b = term_name(&tn, NULL), *c = term_name(&tn, "c");
  assert_string_equal(a, "a?[1m");
  assert_string_equal(b, "");
  assert_string_equal(c, "c");
  char big[TERM_NAMES_MAX + 10];
  memset(big, 'x', sizeof big - 1);
  big[sizeof big - 1] = 0;
  assert_int_equal(strlen(term_name(&tn, big)), TERM_NAMES_MAX - 1);
}

static void fputs_keeps_newlines(void **state) {
  (void)state;
  char out[64] = "";
  FILE *f = fmemopen(out, sizeof out, "w");
  assert_non_null(f);
  assert_int_equal(term_fputs("l1 \033]0;t\007\nl2 \xc2\x9b" "2J\t\r\n", f), 0);
  fclose(f);
  assert_string_equal(out, "l1 ?]0;t?\nl2 ?2J\t?\n");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(replaces_controls),
      cmocka_unit_test(cuts_to_the_buffer),
      cmocka_unit_test(names_at_once),
      cmocka_unit_test(fputs_keeps_newlines),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
