/* test_fs.c: fs_mkdir_p creates a tree and names the directory it cannot create; fs_read_file
 * reads a whole file, refuses what its options exclude, and names the file it cannot read;
 * fs_check_input says what a non-regular input is; fs_tmp_* never follow a planted symlink. */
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

static char *slurp_text(const char *p) {
  char *s = NULL;
  return fs_read_file(p, NULL, &s, NULL, NULL) == HL_OK ? s : NULL;
}

static void check_input_says_what_it_is(void **state) {
  (void)state;
  char f[512], fifo[512], why[300];
  HlError e;
  snprintf(f, sizeof f, "%s/regular.txt", root);
  FILE *fp = fopen(f, "w");
  fputs("0123456789", fp);
  fclose(fp);
  assert_null(fs_describe(f, why, sizeof why));
  assert_int_equal(fs_check_input(f, 0, &e), HL_OK);
  assert_int_equal(fs_check_input(f, 10, &e), HL_OK);
  assert_int_equal(fs_check_input(f, 9, &e), HL_ERR_LIMIT);
  assert_string_equal(e.file, f);
  assert_non_null(strstr(e.msg, "larger than"));
  assert_string_equal(fs_describe(root, why, sizeof why), "is a directory");
  assert_int_equal(fs_check_input(root, 0, &e), HL_ERR_INPUT);
  assert_string_equal(e.msg, "is a directory, not a regular file");
  assert_int_equal(fs_check_input("/dev/zero", FS_MAX_TABLE_BYTES, &e), HL_ERR_INPUT);
  assert_string_equal(e.file, "/dev/zero");
  assert_string_equal(e.msg, "is a character device, not a regular file");
  snprintf(fifo, sizeof fifo, "%s/pipe", root);
  assert_int_equal(mkfifo(fifo, 0600), 0);
  assert_string_equal(fs_describe(fifo, why, sizeof why), "is a FIFO (named pipe)");
  assert_int_equal(fs_check_input(fifo, 0, NULL), HL_ERR_INPUT);
  snprintf(f, sizeof f, "%s/missing", root);
  assert_string_equal(fs_describe(f, why, sizeof why), "does not exist");
  assert_int_equal(fs_check_input(f, 0, &e), HL_ERR_IO);
  assert_string_equal(e.msg, "does not exist");
}

static void tmp_never_follows_a_planted_symlink(void **state) {
  (void)state;
  char target[512], victim[512], planted[600];
  snprintf(target, sizeof target, "%s/table.md", root);
  snprintf(victim, sizeof victim, "%s/victim.txt", root);
  FILE *fp = fopen(victim, "w");
  fputs("keep me", fp);
  fclose(fp);
  /* the fixed names writers used to take */
  snprintf(planted, sizeof planted, "%s.tmp", target);
  assert_int_equal(symlink(victim, planted), 0);
  FsTmp t;
  HlError e;
  assert_int_equal(fs_tmp_open(&t, target, &e), HL_OK);
  assert_string_not_equal(t.tmp, planted);
  fputs("new contents", t.f);
  assert_int_equal(fs_tmp_commit(&t, true, &e), HL_OK);
  char *s = slurp_text(victim);
  assert_string_equal(s, "keep me");
  hl_free(s);
  s = slurp_text(target);
  assert_string_equal(s, "new contents");
  hl_free(s);
  struct stat st;
  assert_int_equal(lstat(t.tmp, &st), -1); /* renamed away */
  assert_int_equal(lstat(planted, &st), 0); /* the planted link is left alone */
  assert_true(S_ISLNK(st.st_mode));
}

static void tmp_names_are_unique_and_abort_removes(void **state) {
  (void)state;
  char target[512];
  snprintf(target, sizeof target, "%s/same.json", root);
  FsTmp a, b;
  assert_int_equal(fs_tmp_open(&a, target, NULL), HL_OK);
  assert_int_equal(fs_tmp_open(&b, target, NULL), HL_OK);
  assert_string_not_equal(a.tmp, b.tmp);
  fputs("a", a.f);
  fputs("b", b.f);
  assert_int_equal(fs_tmp_commit(&a, false, NULL), HL_OK);
  fs_tmp_abort(&b);
  struct stat st;
  assert_int_equal(lstat(b.tmp, &st), -1);
  char *s = slurp_text(target);
  assert_string_equal(s, "a");
  hl_free(s);
  /* a directory that does not exist: the temporary is named in the error */
  HlError e;
  assert_int_equal(fs_tmp_open(&a, "/nonexistent-dir/x.md", &e), HL_ERR_IO);
  assert_non_null(strstr(e.file, "/nonexistent-dir/x.md.tmp-"));
  assert_string_equal(e.msg, "cannot create");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(mkdir_p_tree),
      cmocka_unit_test(mkdir_p_names_the_blocking_directory),
      cmocka_unit_test(read_whole_file),
      cmocka_unit_test(read_errors),
      cmocka_unit_test(check_input_says_what_it_is),
      cmocka_unit_test(tmp_never_follows_a_planted_symlink),
      cmocka_unit_test(tmp_names_are_unique_and_abort_removes),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
