/* test_error.c: the one error value: setters, code names, and the rendering of a located error
 * (the study line quoted with a caret, like the language's diagnostics). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "hypoload/error.h"

static void test_codes_and_setters(void **state) {
  (void)state;
  assert_string_equal(hl_status_name(HL_ERR_NOMEM), "HL_ERR_NOMEM");
  assert_string_equal(hl_status_message(HL_OK), "ok");
  assert_string_equal(hl_status_name(12345), "HL_UNKNOWN");
  assert_true(HL_ERR_INTERNAL < 0 && HL_ERR_IO < 0);
  assert_int_equal(hl_error(NULL, HL_ERR_IO, "x %d", 1), HL_ERR_IO); /* NULL sink: code only */
  HlError e;
  assert_int_equal(hl_error(&e, HL_ERR_INPUT, "mass %g kg", 80.0), HL_ERR_INPUT);
  assert_string_equal(e.msg, "mass 80 kg");
  assert_int_equal(e.line, 0);
  hl_error_prefix(&e, "subject '%s': ", "P01");
  assert_string_equal(e.msg, "subject 'P01': mass 80 kg");
  assert_int_equal(e.code, HL_ERR_INPUT);
  HlLoc at = {"s.study", 3, 7};
  hl_error_locate(&e, at);
  assert_string_equal(e.file, "s.study");
  HlLoc other = {"t.study", 9, 1};
  hl_error_locate(&e, other); /* keeps the first place */
  assert_int_equal(e.line, 3);
  hl_error_clear(&e);
  assert_int_equal(e.code, HL_OK);
}

static void test_format_quotes_the_line(void **state) {
  (void)state;
  char path[] = "/tmp/test_error_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  const char *text = "subject P {\n  mass = -80 kg\n}\n";
  assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
  close(fd);
  HlError e;
  HlLoc at = {path, 2, 10};
  hl_error_at(&e, HL_ERR_INPUT, at, "mass must be positive");
  char out[512], want[512];
  size_t n = hl_error_format(&e, out, sizeof out);
  snprintf(want, sizeof want, "%s:2:10: error: mass must be positive\n      mass = -80 kg\n             ^\n", path);
  assert_string_equal(out, want);
  assert_int_equal(n, strlen(want));
  /* a short buffer: truncated, NUL-terminated, the needed length returned */
  char small[8];
  assert_int_equal(hl_error_format(&e, small, sizeof small), strlen(want));
  assert_int_equal(strlen(small), 7);
  /* no place; a file without a line; a file that cannot be read */
  hl_error(&e, HL_ERR_IO, "disk full");
  hl_error_format(&e, out, sizeof out);
  assert_string_equal(out, "error: disk full\n");
  HlLoc f = {"model.osim", 0, 0};
  hl_error_at(&e, HL_ERR_INPUT, f, "no bodies");
  hl_error_format(&e, out, sizeof out);
  assert_string_equal(out, "model.osim: error: no bodies\n");
  unlink(path);
  hl_error_at(&e, HL_ERR_INPUT, at, "gone");
  hl_error_format(&e, out, sizeof out);
  snprintf(want, sizeof want, "%s:2:10: error: gone\n", path);
  assert_string_equal(out, want);
}

static void test_quote_long_and_bad_bytes(void **state) {
  (void)state;
  char line[400];
  memset(line, 'a', sizeof line);
  line[300] = 'X';
  char out[1024] = "";
  hl_error_quote(out, sizeof out, line, sizeof line, 301, 3);
  /* cut on both sides, the caret under the X, a 3-character underline */
  const char *caret = strchr(out, '\n') + 1;
  const char *x = strchr(out, 'X');
  assert_non_null(x);
  assert_int_equal(strchr(caret, '^') - caret, x - out);
  assert_non_null(strstr(out, "^~~\n"));
  assert_int_equal(strncmp(out, "    ...", 7), 0);
  char bad[] = {'a', '\x01', (char)0xff, 'b'};
  out[0] = '\0';
  hl_error_quote(out, sizeof out, bad, sizeof bad, 4, 1);
  assert_string_equal(out, "    a??b\n       ^\n");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_codes_and_setters),
      cmocka_unit_test(test_format_quotes_the_line),
      cmocka_unit_test(test_quote_long_and_bad_bytes),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
