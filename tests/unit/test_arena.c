/* test_arena.c: the region allocator and the failing-allocation hook. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/arena.h"

static void test_arena_alignment_and_reuse(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  for (int i = 1; i < 2000; i++) {
    char *p = arena_alloc(&a, (size_t)i);
    assert_non_null(p);
    assert_int_equal((uintptr_t)p % 16, 0);
    memset(p, 0xab, (size_t)i);
  }
  char *big = arena_alloc(&a, 1 << 20); /* larger than a block */
  assert_non_null(big);
  memset(big, 1, 1 << 20);
  assert_string_equal(arena_strdup(&a, "knee_angle_r"), "knee_angle_r");
  arena_free(&a);
  assert_null(a.head);
}

static void test_arena_calloc_overflow_is_null(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  assert_null(arena_calloc(&a, SIZE_MAX / 2, 4));
  assert_null(hl_calloc(SIZE_MAX / 2, 4));
  arena_free(&a);
}

static void test_alloc_fail_at_n(void **state) {
  (void)state;
  Arena a;
  arena_init(&a);
  hl_alloc_fail_at(1);
  assert_null(arena_alloc(&a, 10)); /* first allocation fails cleanly */
  assert_non_null(arena_alloc(&a, 10)); /* then allocation works again */
  arena_free(&a);
  hl_alloc_fail_at(0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_arena_alignment_and_reuse),
      cmocka_unit_test(test_arena_calloc_overflow_is_null),
      cmocka_unit_test(test_alloc_fail_at_n),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
