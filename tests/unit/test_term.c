/* test_term.c: term_safe replaces every control character (C0, DEL, UTF-8 C1) by '?', keeps
 * other text (UTF-8 included) and cuts to the buffer. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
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

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(replaces_controls),
      cmocka_unit_test(cuts_to_the_buffer),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
