/* oracle_dir.h: test helper: where the OpenSim oracle data live ($HYPOLOAD_ORACLE, default
 * ../shared/oracle beside the project; never copied into it) and the skip of a test that needs
 * them when they are absent. Include after <cmocka.h>. */
#ifndef ORACLE_DIR_H
#define ORACLE_DIR_H

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

static inline const char *oracle_dir(void) {
  const char *env = getenv("HYPOLOAD_ORACLE");
  return env && *env ? env : "../shared/oracle";
}

static inline int oracle_present(void) {
  struct stat st;
  return stat(oracle_dir(), &st) == 0 && S_ISDIR(st.st_mode);
}

/* The oracle file REL (relative to the oracle folder). Skips the running test when the oracle is
 * absent, so call it before the test allocates. The string lives for the next 15 calls. */
static inline const char *oracle_file(const char *rel) {
  if (!oracle_present()) {
    print_message("SKIP: the OpenSim oracle data are absent (%s)\n", oracle_dir());
    skip();
  }
  static char pool[16][PATH_MAX];
  static unsigned next;
  char *b = pool[next++ % 16];
  snprintf(b, PATH_MAX, "%s%s%s", oracle_dir(), rel[0] == '/' ? "" : "/", rel);
  return b;
}

static inline void oracle_skip_test(void **state) {
  (void)state;
  oracle_file("");
}

/* For a group whose setup reads the oracle: cmocka_run_group_tests, or, when the oracle is
 * absent, the same tests each skipped (a group setup cannot skip). */
static inline int oracle_skip_group(const char *name, const struct CMUnitTest *tests, size_t n) {
  struct CMUnitTest *c = calloc(n, sizeof *c);
  if (!c) return 1;
  for (size_t i = 0; i < n; i++) c[i].name = tests[i].name, c[i].test_func = oracle_skip_test;
  int rc = _cmocka_run_group_tests(name, c, n, NULL, NULL);
  free(c);
  return rc;
}
#define oracle_run_group_tests(tests, setup, teardown)                          \
  (oracle_present() ? cmocka_run_group_tests(tests, setup, teardown)           \
                    : oracle_skip_group(#tests, tests, sizeof tests / sizeof *tests))

#endif
