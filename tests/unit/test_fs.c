/* test_fs.c: fs_mkdir_p creates a tree and names the directory it cannot create; fs_read_file
 * reads a whole file, refuses what its options exclude, and names the file it cannot read. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/fs.h"

static char root[256];

static int setup(void **state) {
  (void)state;
  snprintf(root, sizeof root, "/tmp/hl_test_fs_%ld", (long)getpid());
  return mkdir(root, 0700);
}

static int teardown(void **state) {
  (void)state;
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  return system(cmd) == 0 ? 0 : -1;
}

static int is_dir(const char *p) {
  struct stat st;
  return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static void mkdir_p_tree(void **state) {
  (void)state;
  char d[512];
  snprintf(d, sizeof d, "%s/a/b/c", root);
  HlError e;
  assert_int_equal(fs_mkdir_p(d, 0777, &e), HL_OK);
  assert_true(is_dir(d));
  assert_int_equal(fs_mkdir_p(d, 0777, &e), HL_OK); /* existing: fine */
  snprintf(d, sizeof d, "%s/a/b/", root);
  assert_int_equal(fs_mkdir_p(d, 0777, NULL), HL_OK); /* trailing slash */
}

static void mkdir_p_names_the_blocking_directory(void **state) {
  (void)state;
  char f[512], d[600];
  snprintf(f, sizeof f, "%s/file", root);
  FILE *fp = fopen(f, "w");
  assert_non_null(fp);
  fclose(fp);
  snprintf(d, sizeof d, "%s/x/y", f);
  HlError e;
  assert_int_equal(fs_mkdir_p(d, 0777, &e), HL_ERR_IO);
  assert_int_equal(e.code, HL_ERR_IO);
  char want[600];
  snprintf(want, sizeof want, "%s/x", f); /* the first one that cannot be made */
  assert_string_equal(e.file, want);
  assert_string_equal(e.msg, "cannot create directory");
  assert_int_equal(errno, ENOTDIR);
  char long_path[5000];
  memset(long_path, 'a', sizeof long_path - 1);
  long_path[sizeof long_path - 1] = '\0';
  assert_int_equal(fs_mkdir_p(long_path, 0777, &e), HL_ERR_LIMIT);
}

static void read_whole_file(void **state) {
  (void)state;
  char f[512];
  snprintf(f, sizeof f, "%s/data.txt", root);
  FILE *fp = fopen(f, "wb");
  assert_non_null(fp);
  /* larger than one read chunk, with a NUL inside */
  for (int i = 0; i < 200000; i++) fputc(i == 7 ? 0 : 'a' + i % 26, fp);
  fclose(fp);
  char *s;
  size_t n;
  HlError e;
  assert_int_equal(fs_read_file(f, NULL, &s, &n, &e), HL_OK);
  assert_int_equal(n, 200000);
  assert_int_equal(s[7], 0);
  assert_int_equal(s[8], 'a' + 8);
  assert_int_equal(s[n], 0);
  hl_free(s);
  assert_int_equal(fs_read_file(f, &(FsReadOpts){200000, true}, &s, &n, &e), HL_OK);
  hl_free(s);
  assert_int_equal(fs_read_file(f, &(FsReadOpts){199999, false}, &s, &n, &e), HL_ERR_LIMIT);
  assert_null(s);
  assert_string_equal(e.file, f);
  assert_string_equal(e.msg, "not a regular file or too large");
}

static void read_errors(void **state) {
  (void)state;
  char f[512];
  snprintf(f, sizeof f, "%s/missing.txt", root);
  char *s = (char *)1;
  HlError e;
  assert_int_equal(fs_read_file(f, NULL, &s, NULL, &e), HL_ERR_IO);
  assert_null(s);
  assert_int_equal(errno, ENOENT);
  assert_string_equal(e.file, f);
  assert_string_equal(e.msg, "cannot open: No such file or directory");
  assert_int_equal(fs_read_file(root, &(FsReadOpts){0, true}, &s, NULL, &e), HL_ERR_LIMIT);
  assert_int_equal(fs_read_file(f, NULL, &s, NULL, NULL), HL_ERR_IO); /* NULL error: code only */
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(mkdir_p_tree),
      cmocka_unit_test(mkdir_p_names_the_blocking_directory),
      cmocka_unit_test(read_whole_file),
      cmocka_unit_test(read_errors),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
