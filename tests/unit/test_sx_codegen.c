/* test_sx_codegen.c: generated C against the tape VM (1e-14 relative), the disk cache (hit,
 * temp-file discipline, $XDG_CACHE_HOME), fallback without a compiler, compiler errors, and
 * concurrent compiles of one function. Everything runs in a temporary cache directory. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <dirent.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "hypoload/sx.h"
#include "test_sx_chain.h"
#include "test_sx_random.h"

static char dir[256];

static int count_files(const char *d, const char *prefix, const char *suffix) {
  DIR *dp = opendir(d);
  int n = 0;
  struct dirent *e;
  if (!dp) return -1;
  while ((e = readdir(dp))) {
    size_t l = strlen(e->d_name), ls = strlen(suffix);
    if (!strncmp(e->d_name, prefix, strlen(prefix)) && l >= ls && !strcmp(e->d_name + l - ls, suffix)) n++;
  }
  closedir(dp);
  return n;
}

static void rm_tree(const char *d) {
  DIR *dp = opendir(d);
  struct dirent *e;
  char p[600];
  if (!dp) return;
  while ((e = readdir(dp))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", d, e->d_name);
    struct stat st;
    if (!stat(p, &st) && S_ISDIR(st.st_mode))
      rm_tree(p);
    else
      unlink(p);
  }
  closedir(dp);
  rmdir(d);
}

static int setup(void **state) {
  (void)state;
  snprintf(dir, sizeof dir, "/tmp/hypoload-sx-test-XXXXXX");
  return mkdtemp(dir) ? 0 : -1;
}
static int teardown(void **state) {
  (void)state;
  rm_tree(dir);
  return 0;
}

/* VM and generated code on the same inputs, every output element */
static void compare(SxFunc *vm, SxFunc *gen, int nin, const double *const *in, double *worst) {
  (void)nin;
  size_t nw = sx_func_work(vm);
  double *w = malloc(nw * sizeof *w);
  for (int o = 0; o < sx_func_n_out(vm); o++) {
    uint32_t n = sx_func_out_size(vm, o);
    double *a = calloc(n + 1, sizeof *a), *b = calloc(n + 1, sizeof *b);
    double *oa[8] = {0}, *ob[8] = {0};
    oa[o] = a;
    ob[o] = b;
    sx_func_eval_vm(vm, in, oa, w);
    sx_func_eval(gen, in, ob, w);
    for (uint32_t k = 0; k < n; k++) {
      double e = a[k] == b[k] ? 0 : fabs(a[k] - b[k]) / fmax(fabs(a[k]), 1e-300);
      if (e > *worst) *worst = e;
      assert_true(e <= 1e-14);
    }
    free(a);
    free(b);
  }
  free(w);
}

static void test_sx_generated_code_agrees_with_the_vm(void **state) {
  (void)state;
  SxCodegenOpts o = {dir, NULL, NULL};
  HlError err = {0};
  double worst = 0;
  /* the chain, its Jacobian and Hessian */
  SxFunc *f = chain_func(6, &err), *fg = chain_func(6, &err);
  SxFunc *J = sx_func_jacobian(f, 0, 0, &err), *H = sx_func_hessian(f, 0, 0, &err);
  SxFunc *Jg = sx_func_jacobian(f, 0, 0, &err), *Hg = sx_func_hessian(f, 0, 0, &err);
  int rc = sx_func_compile(fg, &o, &err);
  if (rc == HL_INFO_FALLBACK) {
    printf("no C compiler: %s\n", err.msg);
    skip();
  }
  assert_int_equal(rc, HL_OK);
  assert_int_equal(sx_func_compile(Jg, &o, &err), HL_OK);
  assert_int_equal(sx_func_compile(Hg, &o, &err), HL_OK);
  assert_true(sx_func_is_compiled(fg) && !sx_func_is_compiled(f));
  double x[18], lam[6] = {1, -2, 3, 0.5, 1, 2};
  chain_point(6, x);
  const double *in[2] = {x, lam};
  compare(f, fg, 1, in, &worst);
  compare(J, Jg, 1, in, &worst);
  compare(H, Hg, 2, in, &worst);
  /* a random graph with every op */
  SxGraph *g = sx_graph_new();
  Rng r = {4242};
  Sx xs[8], out[6], pool[3000];
  sx_sym_vec(g, "x", 8, xs);
  random_dag(g, &r, 8, xs, 2500, 30, 6, out, pool, 3000);
  out[0] = sx_div(sx_num(g, 1.0), sx_sub(xs[0], xs[0])); /* folds to a constant inf */
  out[1] = sx_sqrt(sx_neg(sx_sq(sx_addc(xs[1], 10.0))));  /* NaN at run time */
  SxFunc *R = sx_func_new("rand", 1, &(SxVec){"x", 8, xs}, 1, &(SxVec){"y", 6, out}, &err);
  SxFunc *Rg = sx_func_new("rand", 1, &(SxVec){"x", 8, xs}, 1, &(SxVec){"y", 6, out}, &err);
  assert_int_equal(sx_func_compile(Rg, &o, &err), HL_OK);
  double xv[8];
  for (int t = 0; t < 5; t++) {
    for (int k = 0; k < 8; k++) xv[k] = rng_unif(&r, -2, 2);
    const double *ri[1] = {xv};
    double a[6], b[6], w[4096];
    double *oa[1] = {a}, *ob[1] = {b};
    assert_true(sx_func_work(R) < 4096);
    sx_func_eval_vm(R, ri, oa, w);
    sx_func_eval(Rg, ri, ob, w);
    assert_true(isinf(a[0]) && isinf(b[0]) && isnan(a[1]) && isnan(b[1]));
    for (int k = 2; k < 6; k++) assert_true(a[k] == b[k] || fabs(a[k] - b[k]) <= 1e-14 * fabs(a[k]));
  }
  /* batches run the generated code too */
  double X[18 * 5], T[6 * 5], Tv[6 * 5], w[1024];
  for (int p = 0; p < 5; p++) chain_point(6, X + 18 * p), X[18 * p] += 0.1 * p;
  const double *bi[1] = {X};
  double *bo[1] = {T}, *bov[1] = {Tv};
  sx_func_eval_batch(fg, 5, bi, NULL, bo, NULL, 2, w);
  sx_func_eval_batch(f, 5, bi, NULL, bov, NULL, 1, w);
  assert_memory_equal(T, Tv, sizeof T);
  printf("VM vs generated code: worst relative difference %.1e\n", worst);
  sx_func_free(f);
  sx_func_free(fg);
  sx_func_free(J);
  sx_func_free(Jg);
  sx_func_free(H);
  sx_func_free(Hg);
  sx_func_free(R);
  sx_func_free(Rg);
  sx_graph_free(g);
  assert_int_equal(count_files(dir, "tmp_", ""), 0); /* no temporary file left behind */
}

/* a tape too long for one C function is split into parts that share the work vector */
static void test_sx_large_tapes_are_split_and_agree(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Rng r = {77};
  Sx xs[8], out[4], *pool = malloc(20000 * sizeof *pool);
  sx_sym_vec(g, "x", 8, xs);
  random_dag(g, &r, 8, xs, 16000, 60, 4, out, pool, 20000);
  SxFunc *R = sx_func_new("big", 1, &(SxVec){"x", 8, xs}, 1, &(SxVec){"y", 4, out}, NULL);
  SxFunc *Rg = sx_func_new("big", 1, &(SxVec){"x", 8, xs}, 1, &(SxVec){"y", 4, out}, NULL);
  assert_true(sx_func_n_instr(R) > 6000);
  SxCodegenOpts o = {dir, NULL, "-O0"}; /* the split is what is tested; keep the compile quick */
  int rc = sx_func_compile(Rg, &o, NULL);
  if (rc == HL_INFO_FALLBACK) skip();
  assert_int_equal(rc, HL_OK);
  double xv[8], a[4], b[4], *w = malloc(sx_func_work(R) * sizeof *w);
  for (int k = 0; k < 8; k++) xv[k] = rng_unif(&r, -2, 2);
  const double *in[1] = {xv};
  double *oa[1] = {a}, *ob[1] = {b};
  sx_func_eval_vm(R, in, oa, w);
  sx_func_eval(Rg, in, ob, w);
  for (int k = 0; k < 4; k++) assert_true(a[k] == b[k] || fabs(a[k] - b[k]) <= 1e-14 * fabs(a[k]));
  free(w);
  free(pool);
  sx_func_free(R);
  sx_func_free(Rg);
  sx_graph_free(g);
}

static void test_sx_second_compile_loads_from_the_cache(void **state) {
  (void)state;
  SxCodegenOpts o = {dir, NULL, NULL};
  HlError err = {0};
  SxFunc *a = chain_func(3, &err), *b = chain_func(3, &err);
  if (sx_func_compile(a, &o, &err) == HL_INFO_FALLBACK) skip();
  char so[600];
  DIR *dp = opendir(dir);
  struct dirent *e;
  struct stat st1, st2;
  char want[64];
  snprintf(want, sizeof want, "sx_%016llx_", (unsigned long long)sx_func_hash(a));
  so[0] = 0;
  while ((e = readdir(dp)))
    if (!strncmp(e->d_name, want, strlen(want))) snprintf(so, sizeof so, "%s/%s", dir, e->d_name);
  closedir(dp);
  assert_true(so[0] != 0);
  assert_int_equal(stat(so, &st1), 0);
  assert_int_equal(sx_func_hash(a), sx_func_hash(b));
  assert_int_equal(sx_func_compile(b, &o, &err), HL_OK);
  assert_int_equal(stat(so, &st2), 0);
  assert_true(st1.st_mtim.tv_sec == st2.st_mtim.tv_sec && st1.st_mtim.tv_nsec == st2.st_mtim.tv_nsec && st1.st_ino == st2.st_ino);
  assert_true(sx_func_is_compiled(b));
  sx_func_free(a);
  sx_func_free(b);
}

static void test_sx_default_cache_dir_honours_xdg(void **state) {
  (void)state;
  char xdg[300];
  snprintf(xdg, sizeof xdg, "%s/xdg", dir);
  const char *old = getenv("XDG_CACHE_HOME");
  char *saved = old ? strdup(old) : NULL;
  setenv("XDG_CACHE_HOME", xdg, 1);
  HlError err = {0};
  SxFunc *a = chain_func(2, &err);
  int rc = sx_func_compile(a, NULL, &err);
  if (saved) {
    setenv("XDG_CACHE_HOME", saved, 1);
    free(saved);
  } else {
    unsetenv("XDG_CACHE_HOME");
  }
  if (rc == HL_INFO_FALLBACK) skip();
  assert_int_equal(rc, HL_OK);
  char sub[320];
  snprintf(sub, sizeof sub, "%s/hypoload", xdg);
  assert_int_equal(count_files(sub, "sx_", ".so"), 1);
  sx_func_free(a);
}

static void test_sx_missing_compiler_falls_back_to_the_vm(void **state) {
  (void)state;
  SxCodegenOpts o = {dir, "/nonexistent/hypoload-cc", NULL};
  HlError err = {0};
  SxFunc *a = chain_func(2, &err);
  assert_int_equal(sx_func_compile(a, &o, &err), HL_INFO_FALLBACK);
  assert_non_null(strstr(err.msg, "not found; function 'chain' uses the tape VM"));
  assert_false(sx_func_is_compiled(a));
  double x[6] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, t[2], th[2], w[256];
  const double *in[1] = {x};
  double *out[1] = {t};
  sx_func_eval(a, in, out, w);
  chain_hand(2, x, th);
  assert_true(fabs(t[0] - th[0]) < 1e-12 && fabs(t[1] - th[1]) < 1e-12);
  /* a compiler that fails is an error with its message, and the VM stays */
  SxCodegenOpts bad = {dir, NULL, "-O2 --no-such-option-for-hypoload"};
  assert_int_equal(sx_func_compile(a, &bad, &err), HL_ERR_TOOL);
  assert_non_null(strstr(err.msg, "C compiler 'cc' failed"));
  assert_false(sx_func_is_compiled(a));
  assert_int_equal(count_files(dir, "tmp_", ""), 0);
  sx_func_free(a);
}

typedef struct {
  SxFunc *f;
  int rc;
} Job;
static void *compile_job(void *p) {
  Job *j = p;
  SxCodegenOpts o = {dir, NULL, "-O1"};
  j->rc = sx_func_compile(j->f, &o, NULL);
  return NULL;
}

static void test_sx_concurrent_compiles_of_one_function(void **state) {
  (void)state;
  Job j[3];
  pthread_t t[3];
  for (int k = 0; k < 3; k++) j[k].f = chain_func(5, NULL);
  for (int k = 0; k < 3; k++) pthread_create(&t[k], NULL, compile_job, &j[k]);
  for (int k = 0; k < 3; k++) pthread_join(t[k], NULL);
  for (int k = 0; k < 3; k++) {
    if (j[k].rc == HL_INFO_FALLBACK) skip();
    assert_int_equal(j[k].rc, HL_OK);
    assert_true(sx_func_is_compiled(j[k].f));
  }
  assert_int_equal(count_files(dir, "tmp_", ""), 0);
  double x[15], t1[5], t2[5], w[512];
  chain_point(5, x);
  const double *in[1] = {x};
  double *o1[1] = {t1}, *o2[1] = {t2};
  sx_func_eval(j[2].f, in, o1, w);
  sx_func_eval_vm(j[2].f, in, o2, w);
  assert_memory_equal(t1, t2, sizeof t1);
  for (int k = 0; k < 3; k++) sx_func_free(j[k].f);
}

static void test_sx_write_c_emits_the_named_entry_points(void **state) {
  (void)state;
  SxFunc *a = chain_func(2, NULL);
  char p[320];
  snprintf(p, sizeof p, "%s/chain.c", dir);
  assert_int_equal(sx_func_write_c(a, "chain2", p, NULL), HL_OK);
  FILE *fp = fopen(p, "r");
  char buf[8192];
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  buf[n] = 0;
  fclose(fp);
  assert_non_null(strstr(buf, "void chain2(const double *const *in, double *const *out, double *w)"));
  assert_non_null(strstr(buf, "void chain2_batch("));
  HlError err = {0};
  assert_int_equal(sx_func_write_c(a, "x", "/nonexistent-dir/x.c", &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "/nonexistent-dir/x.c: cannot write generated C"));
  sx_func_free(a);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sx_generated_code_agrees_with_the_vm),
      cmocka_unit_test(test_sx_large_tapes_are_split_and_agree),
      cmocka_unit_test(test_sx_second_compile_loads_from_the_cache),
      cmocka_unit_test(test_sx_default_cache_dir_honours_xdg),
      cmocka_unit_test(test_sx_missing_compiler_falls_back_to_the_vm),
      cmocka_unit_test(test_sx_concurrent_compiles_of_one_function),
      cmocka_unit_test(test_sx_write_c_emits_the_named_entry_points),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
