/* test_utf8.c: the UTF-8 decoder accepts exactly the valid sequences; the encoder inverts it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/utf8.h"

static size_t dec(const char *s, size_t n, unsigned *cp) {
  return utf8_decode((const unsigned char *)s, n, cp);
}

static void valid_sequences(void **state) {
  (void)state;
  unsigned cp = 0;
  assert_int_equal(dec("A", 1, &cp), 1);
  assert_int_equal(cp, 'A');
  assert_int_equal(dec("\xC3\xA9", 2, &cp), 2); /* e acute */
  assert_int_equal(cp, 0xE9);
  assert_int_equal(dec("\xE2\x82\xAC", 3, &cp), 3); /* euro sign */
  assert_int_equal(cp, 0x20AC);
  assert_int_equal(dec("\xF0\x9F\x98\x80", 4, &cp), 4); /* U+1F600 */
  assert_int_equal(cp, 0x1F600);
  assert_int_equal(dec("\xF4\x8F\xBF\xBF", 4, NULL), 4); /* U+10FFFF, the last one */
}

static void invalid_sequences(void **state) {
  (void)state;
  assert_int_equal(dec("\x80", 1, NULL), 0);             /* lone continuation byte */
  assert_int_equal(dec("\xC0\xAF", 2, NULL), 0);         /* overlong '/' */
  assert_int_equal(dec("\xE0\x80\xAF", 3, NULL), 0);     /* overlong, 3 bytes */
  assert_int_equal(dec("\xED\xA0\x80", 3, NULL), 0);     /* surrogate U+D800 */
  assert_int_equal(dec("\xF4\x90\x80\x80", 4, NULL), 0); /* past U+10FFFF */
  assert_int_equal(dec("\xF5\x80\x80\x80", 4, NULL), 0); /* lead byte never used */
  assert_int_equal(dec("\xE2\x82\xAC", 2, NULL), 0);     /* cut off by the end */
  assert_int_equal(dec("\xC3(", 2, NULL), 0);            /* not a continuation */
}

static void encode_round_trip(void **state) {
  (void)state;
  const unsigned cps[] = {0, 0x7F, 0x80, 0x7FF, 0x800, 0xFFFF, 0x10000, 0x10FFFF};
  const size_t lens[] = {1, 1, 2, 2, 3, 3, 4, 4};
  for (size_t i = 0; i < sizeof cps / sizeof cps[0]; i++) {
    char b[4];
    unsigned back = 0xFFFFFFFFu;
    assert_int_equal(utf8_encode(cps[i], b), lens[i]);
    assert_int_equal(dec(b, lens[i], &back), lens[i]);
    assert_int_equal(back, cps[i]);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(valid_sequences),
      cmocka_unit_test(invalid_sequences),
      cmocka_unit_test(encode_round_trip),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
