/* test_run.c: SHA-256 against the FIPS 180-4 / NIST examples, incremental hashing, inputs that are
 * no regular file, the JSON check of cache records, job filters. */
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

#include "run.h"
#include "run_impl.h"

static void hex_of(const char *s, char hex[65]) { run_sha256_hex(s, strlen(s), hex); }

static void test_run_sha256_nist_vectors(void **st) {
  (void)st;
  char h[65];
  hex_of("", h);
  assert_string_equal(h, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  hex_of("abc", h);
  assert_string_equal(h, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  hex_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", h);
  assert_string_equal(h, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  hex_of("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu", h);
  assert_string_equal(h, "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
}

static void test_run_sha256_million_a_incremental(void **st) {
  (void)st;
  RunSha256 s;
  uint8_t d[32], chunk[997];
  memset(chunk, 'a', sizeof chunk);
  run_sha256_init(&s);
  size_t left = 1000000;
  while (left) { /* odd chunk size: crosses block boundaries at every offset */
    size_t n = left < sizeof chunk ? left : sizeof chunk;
    run_sha256_update(&s, chunk, n);
    left -= n;
  }
  run_sha256_final(&s, d);
  static const uint8_t want[32] = {0xcd, 0xc7, 0x6e, 0x5c, 0x99, 0x14, 0xfb, 0x92, 0x81, 0xa1, 0xc7,
                                   0xe2, 0x84, 0xd7, 0x3e, 0x67, 0xf1, 0x80, 0x9a, 0x48, 0xa4, 0x97,
                                   0x20, 0x0e, 0x04, 0x6d, 0x39, 0xcc, 0xc7, 0x11, 0x2c, 0xd0};
  assert_memory_equal(d, want, 32);
}

/* Messages of every length 0..200 hashed in one call and byte by byte agree (padding edges 55,
 * 56, 63, 64 included). */
static void test_run_sha256_split_equals_whole(void **st) {
  (void)st;
  uint8_t msg[200], a[32], b[32];
  for (size_t i = 0; i < sizeof msg; i++) msg[i] = (uint8_t)(i * 37 + 11);
  for (size_t n = 0; n <= sizeof msg; n++) {
    RunSha256 s;
    run_sha256_init(&s);
    run_sha256_update(&s, msg, n);
    run_sha256_final(&s, a);
    run_sha256_init(&s);
    for (size_t i = 0; i < n; i++) run_sha256_update(&s, msg + i, 1);
    run_sha256_final(&s, b);
    assert_memory_equal(a, b, 32);
  }
}

static void test_run_sha256_file_missing(void **st) {
  (void)st;
  char h[65];
  assert_int_equal(run_sha256_file("/nonexistent/hypoload/file", h, NULL), HL_ERR_IO);
}

/* A FIFO, a device or a directory is refused, named for what it is, without blocking. */
static void test_run_sha256_file_not_regular(void **st) {
  (void)st;
  char h[65], dir[] = "/tmp/hl_test_run_XXXXXX", fifo[64];
  HlError err;
  assert_non_null(mkdtemp(dir));
  snprintf(fifo, sizeof fifo, "%s/loads.xml", dir);
  assert_int_equal(mkfifo(fifo, 0600), 0);
  assert_int_equal(run_sha256_file(fifo, h, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "loads.xml: is a FIFO"));
  assert_int_equal(run_sha256_file("/dev/null", h, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "/dev/null: is a character device, not a regular file"));
  assert_int_equal(run_sha256_file(dir, h, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "is a directory"));
  unlink(fifo);
  rmdir(dir);
}

static int json_ok(const char *s) { return run_json_valid(s, strlen(s)); }

static void test_run_json_valid(void **st) {
  (void)st;
  assert_true(json_ok("{\"a\": [1, -2.5e3, true, false, null, \"x\\u00e9\\n\"], \"b\": {}}\n"));
  assert_true(json_ok(" [] "));
  assert_false(json_ok(""));
  assert_false(json_ok("{\"a\": 1"));            /* truncated */
  assert_false(json_ok("{\"a\": 1}}"));          /* trailing text */
  assert_false(json_ok("{\"a\" 1}"));
  assert_false(json_ok("{\"a\": 01}"));
  assert_false(json_ok("{\"a\": \"\x01\"}"));    /* raw control character */
  assert_false(json_ok("[1,]"));
  assert_false(json_ok("{\"a\": nul}"));
}

static void test_run_job_matches_filters(void **st) {
  (void)st;
  HlSubject subj = {.name = "P01"};
  HlCondition cond = {.name = "0.17 g"};
  HlTrial trial = {.name = "hop_1"};
  HlProblem prob = {.name = "tracking"};
  HlJob job = {0, 0, 0, 0, "zero", "P01/0.17 g/hop_1/tracking/zero"};
  HlPlan p = {.subjects = &subj, .nsubjects = 1, .conditions = &cond, .nconditions = 1,
              .trials = &trial, .ntrials = 1, .problems = &prob, .nproblems = 1, .jobs = &job, .njobs = 1};
  HlError err;
  const char *f1[] = {"condition=0.17 g"}, *f2[] = {"condition=1 g"}, *f3[] = {"guess=zero", "subject=P01"},
             *f4[] = {"colour=red"}, *f5[] = {"condition"}, *f6[] = {"trial=hop_1", "guess=data"};
  assert_int_equal(run_job_matches(&p, &job, f1, 1, &err), 1);
  assert_int_equal(run_job_matches(&p, &job, f2, 1, &err), 0);
  assert_int_equal(run_job_matches(&p, &job, f3, 2, &err), 1);
  assert_int_equal(run_job_matches(&p, &job, f6, 2, &err), 0);
  assert_int_equal(run_job_matches(&p, &job, NULL, 0, &err), 1);
  assert_int_equal(run_job_matches(&p, &job, f4, 1, &err), -1);
  assert_non_null(strstr(err.msg, "unknown key 'colour'"));
  assert_int_equal(run_job_matches(&p, &job, f5, 1, &err), -1);
  assert_non_null(strstr(err.msg, "expected KEY=VALUE"));
}

static void test_run_echo_executor_specs(void **st) {
  (void)st;
  HlError err;
  Arena a;
  arena_init(&a);
  assert_non_null(run_echo_executor("echo", &a, &err));
  assert_non_null(run_echo_executor("echo:delay=0.5,crash=abc", &a, &err));
  assert_null(run_echo_executor("echoes", &a, &err));
  assert_null(run_echo_executor("echo:delay=-1", &a, &err));
  assert_null(run_echo_executor("echo:speed=3", &a, &err));
  assert_non_null(strstr(err.msg, "unknown executor option 'speed'"));
  assert_string_equal(run_status_name(RUN_CRASHED), "crashed");
  arena_free(&a);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_run_sha256_nist_vectors),
      cmocka_unit_test(test_run_sha256_million_a_incremental),
      cmocka_unit_test(test_run_sha256_split_equals_whole),
      cmocka_unit_test(test_run_sha256_file_missing),
      cmocka_unit_test(test_run_sha256_file_not_regular),
      cmocka_unit_test(test_run_json_valid),
      cmocka_unit_test(test_run_job_matches_filters),
      cmocka_unit_test(test_run_echo_executor_specs),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
