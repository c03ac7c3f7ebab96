/* test_nlp.c: NLP assembly from blocks, IPOPT and NLopt backends on Hock-Schittkowski problems. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/nlp.h"

/* HS071's optimum with exact bounds (IPOPT's bound_relax_factor 0), to 1e-9. */
#define HS071_F 17.0140172891745

/* ---- HS071: min x0 x3 (x0+x1+x2) + x2, x0x1x2x3 >= 25, sum x^2 = 40, 1 <= x <= 5 ---------- */
static const int hs71_jr[] = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2};
static const int hs71_jc[] = {0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
static const int hs71_hr[] = {0, 1, 1, 2, 2, 2, 3, 3, 3, 3};
static const int hs71_hc[] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3};

static int hs71_eval(void *ctx, const double *x, double *o) {
  o[0] = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
  o[1] = x[0] * x[1] * x[2] * x[3];
  o[2] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
  return 0;
}
static int hs71_jac(void *ctx, const double *x, double *j) {
  j[0] = x[3] * (2 * x[0] + x[1] + x[2]);
  j[1] = x[0] * x[3];
  j[2] = x[0] * x[3] + 1;
  j[3] = x[0] * (x[0] + x[1] + x[2]);
  j[4] = x[1] * x[2] * x[3];
  j[5] = x[0] * x[2] * x[3];
  j[6] = x[0] * x[1] * x[3];
  j[7] = x[0] * x[1] * x[2];
  for (int i = 0; i < 4; i++) j[8 + i] = 2 * x[i];
  return 0;
}
static int hs71_hess(void *ctx, const double *x, const double *w, double *h) {
  double s = w[0], l1 = w[1], l2 = w[2];
  h[0] = s * 2 * x[3] + 2 * l2;                 /* (0,0) */
  h[1] = s * x[3] + l1 * x[2] * x[3];           /* (1,0) */
  h[2] = 2 * l2;                                /* (1,1) */
  h[3] = s * x[3] + l1 * x[1] * x[3];           /* (2,0) */
  h[4] = l1 * x[0] * x[3];                      /* (2,1) */
  h[5] = 2 * l2;                                /* (2,2) */
  h[6] = s * (2 * x[0] + x[1] + x[2]) + l1 * x[1] * x[2]; /* (3,0) */
  h[7] = s * x[0] + l1 * x[0] * x[2];           /* (3,1) */
  h[8] = s * x[0] + l1 * x[0] * x[1];           /* (3,2) */
  h[9] = 2 * l2;                                /* (3,3) */
  return 0;
}
static const char *const hs71_names[] = {"f", "product", "sum_of_squares"};
static const NlpFn hs71_fn = {4, 3, 12, hs71_jr, hs71_jc, 10, hs71_hr, hs71_hc,
                              hs71_eval, hs71_jac, hs71_hess, NULL, hs71_names};

/* One block, one instance, identity map: the whole NLP as one function; output 0 the objective. */
static NlpProblem *whole(const NlpFn *fn, int m) {
  NlpProblem *P = nlp_new(fn->n_in, m);
  assert_non_null(P);
  int rows[8];
  rows[0] = NLP_ROW_OBJ;
  for (int i = 1; i < fn->n_out; i++) rows[i] = i - 1;
  int b = nlp_add_block(P, fn, rows, NULL, "whole");
  assert_true(b >= 0);
  int ptr[9], var[8];
  double coef[8];
  for (int i = 0; i < fn->n_in; i++) {
    ptr[i] = i;
    var[i] = i;
    coef[i] = 1;
  }
  ptr[fn->n_in] = fn->n_in;
  NlpInMap map = {NULL, ptr, var, coef};
  assert_int_equal(nlp_add_instance(P, b, 0, 1.0, &map, -1), 0);
  return P;
}

static NlpProblem *hs71_problem(void) {
  NlpProblem *P = whole(&hs71_fn, 2);
  for (int i = 0; i < 4; i++) {
    nlp_zl(P)[i] = 1;
    nlp_zu(P)[i] = 5;
  }
  nlp_gl(P)[0] = 25;
  nlp_gu(P)[0] = NLP_INF;
  nlp_gl(P)[1] = nlp_gu(P)[1] = 40;
  return P;
}

static void test_ipopt_hs071_optimum(void **state) {
  NlpProblem *P = hs71_problem();
  double z[4] = {1, 5, 5, 1}, g[2], lam[2];
  NlpResult r = {.z = z, .g = g, .lambda = lam};
  NlpOption o[] = {{"tol", "1e-10"}, {"bound_relax_factor", "0"}};
  NlpSolveOptions so = {.options = o, .n_options = 2};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  assert_string_equal(r.message, "converged");
  /* Hock & Schittkowski (1981) problem 71: f* = 17.0140173 (printed digits) */
  assert_true(fabs(r.obj - HS071_F) < 1e-9);
  assert_true(fabs(r.obj - 17.0140173) < 1e-7);
  const double xs[4] = {1.0, 4.743, 3.82115, 1.379408};
  for (int i = 0; i < 4; i++) assert_true(fabs(z[i] - xs[i]) < 1e-5);
  assert_true(fabs(g[1] - 40) < 1e-8);
  assert_true(r.iter > 3 && r.iter < 20);
  assert_true(r.eval_s >= 0 && r.eval_s <= r.wall_s);
  nlp_free(P);
}

/* ---- Rosenbrock ------------------------------------------------------------------------- */
static const int rb_jr[] = {0, 0}, rb_jc[] = {0, 1};
static const int rb_hr[] = {0, 1, 1}, rb_hc[] = {0, 0, 1};
static int rb_eval(void *ctx, const double *x, double *o) {
  o[0] = 100 * pow(x[1] - x[0] * x[0], 2) + pow(1 - x[0], 2);
  return 0;
}
static int rb_jac(void *ctx, const double *x, double *j) {
  j[0] = -400 * x[0] * (x[1] - x[0] * x[0]) - 2 * (1 - x[0]);
  j[1] = 200 * (x[1] - x[0] * x[0]);
  return 0;
}
static int rb_hess(void *ctx, const double *x, const double *w, double *h) {
  h[0] = w[0] * (1200 * x[0] * x[0] - 400 * x[1] + 2);
  h[1] = w[0] * (-400 * x[0]);
  h[2] = w[0] * 200;
  return 0;
}
static const NlpFn rb_fn = {2, 1, 2, rb_jr, rb_jc, 3, rb_hr, rb_hc, rb_eval, rb_jac, rb_hess,
                            NULL, NULL};

static void test_ipopt_rosenbrock_optimum(void **state) {
  NlpProblem *P = whole(&rb_fn, 0);
  double z[2] = {-1.2, 1};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"tol", "1e-12"}};
  NlpSolveOptions so = {.options = o, .n_options = 1};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  assert_true(fabs(z[0] - 1) < 1e-8 && fabs(z[1] - 1) < 1e-8);
  assert_true(r.obj < 1e-14);
  nlp_free(P);
}

/* Extended Rosenbrock sum_i 100(x_{i+1} - x_i^2)^2 + (1 - x_i)^2 from one 2-input block used at
 * n-1 instances: shared variables accumulate in the global gradient and Hessian. */
static void test_ipopt_chained_rosenbrock_blocks(void **state) {
  enum { N = 30 };
  NlpProblem *P = nlp_new(N, 0);
  int row = NLP_ROW_OBJ;
  int b = nlp_add_block(P, &rb_fn, &row, NULL, "rosen");
  for (int i = 0; i + 1 < N; i++) {
    int ptr[] = {0, 1, 2}, var[] = {i, i + 1};
    double coef[] = {1, 1};
    NlpInMap map = {NULL, ptr, var, coef};
    assert_int_equal(nlp_add_instance(P, b, 0, 1.0, &map, i), 0);
  }
  double z[N];
  for (int i = 0; i < N; i++) z[i] = 0; /* from -1.2 it finds the local minimum x0 = -0.993 */
  NlpResult r = {.z = z};
  NlpOption o[] = {{"tol", "1e-12"}};
  NlpSolveOptions so = {.options = o, .n_options = 1};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  /* Hessian: diagonal plus first subdiagonal */
  assert_int_equal(nlp_hess_nnz(P), 2 * N - 1);
  for (int i = 0; i < N; i++) assert_true(fabs(z[i] - 1) < 1e-7);
  nlp_free(P);
}

/* ---- HS035: quadratic with one linear inequality, f* = 1/9 at (4/3, 7/9, 4/9) ------------ */
static const int h35_jr[] = {0, 0, 0, 1, 1, 1}, h35_jc[] = {0, 1, 2, 0, 1, 2};
static const int h35_hr[] = {0, 1, 1, 2, 2}, h35_hc[] = {0, 0, 1, 0, 2};
static int h35_eval(void *ctx, const double *x, double *o) {
  o[0] = 9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] * x[0] + 2 * x[1] * x[1] + x[2] * x[2] +
         2 * x[0] * x[1] + 2 * x[0] * x[2];
  o[1] = x[0] + x[1] + 2 * x[2];
  return 0;
}
static int h35_jac(void *ctx, const double *x, double *j) {
  j[0] = -8 + 4 * x[0] + 2 * x[1] + 2 * x[2];
  j[1] = -6 + 4 * x[1] + 2 * x[0];
  j[2] = -4 + 2 * x[2] + 2 * x[0];
  j[3] = 1;
  j[4] = 1;
  j[5] = 2;
  return 0;
}
static int h35_hess(void *ctx, const double *x, const double *w, double *h) {
  h[0] = 4 * w[0];
  h[1] = 2 * w[0];
  h[2] = 4 * w[0];
  h[3] = 2 * w[0];
  h[4] = 2 * w[0];
  return 0;
}
static const NlpFn h35_fn = {3, 2, 6, h35_jr, h35_jc, 5, h35_hr, h35_hc, h35_eval, h35_jac,
                             h35_hess, NULL, NULL};

static NlpProblem *hs35_problem(void) {
  NlpProblem *P = whole(&h35_fn, 1);
  for (int i = 0; i < 3; i++) nlp_zl(P)[i] = 0;
  nlp_gl(P)[0] = -NLP_INF;
  nlp_gu(P)[0] = 3;
  return P;
}

static void test_ipopt_hs035_optimum(void **state) {
  NlpProblem *P = hs35_problem();
  double z[3] = {0.5, 0.5, 0.5};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"tol", "1e-10"}};
  NlpSolveOptions so = {.options = o, .n_options = 1};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  assert_true(fabs(r.obj - 1.0 / 9) < 1e-8);
  assert_true(fabs(z[0] - 4.0 / 3) < 1e-7 && fabs(z[1] - 7.0 / 9) < 1e-7 &&
              fabs(z[2] - 4.0 / 9) < 1e-7);
  nlp_free(P);
}

/* ---- HS006: min (1-x0)^2 s.t. 10(x1 - x0^2) = 0, f* = 0 at (1, 1) ------------------------ */
static const int h6_jr[] = {0, 1, 1}, h6_jc[] = {0, 0, 1};
static const int h6_hr[] = {0}, h6_hc[] = {0};
static int h6_eval(void *ctx, const double *x, double *o) {
  o[0] = (1 - x[0]) * (1 - x[0]);
  o[1] = 10 * (x[1] - x[0] * x[0]);
  return 0;
}
static int h6_jac(void *ctx, const double *x, double *j) {
  j[0] = -2 * (1 - x[0]);
  j[1] = -20 * x[0];
  j[2] = 10;
  return 0;
}
static int h6_hess(void *ctx, const double *x, const double *w, double *h) {
  h[0] = 2 * w[0] - 20 * w[1];
  return 0;
}
static const NlpFn h6_fn = {2, 2, 3, h6_jr, h6_jc, 1, h6_hr, h6_hc, h6_eval, h6_jac, h6_hess,
                            NULL, NULL};

static void test_ipopt_hs006_equality(void **state) {
  NlpProblem *P = whole(&h6_fn, 1);
  double z[2] = {-1.2, 1};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"tol", "1e-12"}};
  NlpSolveOptions so = {.options = o, .n_options = 1};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  assert_true(fabs(z[0] - 1) < 1e-8 && fabs(z[1] - 1) < 1e-8);
  nlp_free(P);
}

/* ---- infeasible: x0^2 + x1^2 <= 1 and x0 + x1 >= 3 ---------------------------------------- */
static const int inf_jr[] = {0, 0, 1, 1, 2, 2}, inf_jc[] = {0, 1, 0, 1, 0, 1};
static const int inf_hr[] = {0, 1}, inf_hc[] = {0, 1};
static int inf_eval(void *ctx, const double *x, double *o) {
  o[0] = x[0] + x[1];
  o[1] = x[0] * x[0] + x[1] * x[1];
  o[2] = x[0] + x[1];
  return 0;
}
static int inf_jac(void *ctx, const double *x, double *j) {
  j[0] = j[1] = 1;
  j[2] = 2 * x[0];
  j[3] = 2 * x[1];
  j[4] = j[5] = 1;
  return 0;
}
static int inf_hess(void *ctx, const double *x, const double *w, double *h) {
  h[0] = h[1] = 2 * w[1];
  return 0;
}
static const char *const inf_names[] = {"f", "disc", "sum"};
static const NlpFn inf_fn = {2, 3, 6, inf_jr, inf_jc, 2, inf_hr, inf_hc, inf_eval, inf_jac,
                             inf_hess, NULL, inf_names};

static void test_ipopt_infeasible_reports_constraint(void **state) {
  NlpProblem *P = whole(&inf_fn, 2);
  nlp_gl(P)[0] = -NLP_INF;
  nlp_gu(P)[0] = 1;
  nlp_gl(P)[1] = 3;
  nlp_gu(P)[1] = NLP_INF;
  double z[2] = {0, 0};
  NlpResult r = {.z = z};
  int st = nlp_solve_ipopt(P, NULL, &r);
  assert_int_equal(st, NLP_INFEASIBLE);
  assert_non_null(strstr(r.message, "infeasible: constraint 'whole' output '"));
  assert_true(r.inf_pr > 0.1);
  nlp_free(P);
}

/* ---- options, progress, limits ---------------------------------------------------------- */
typedef struct {
  int calls, cancel_at;
  char line[160];
} Sink;
static int sink(void *ud, const NlpProgress *p) {
  Sink *s = ud;
  s->calls++;
  nlp_progress_format(p, s->line, sizeof s->line);
  return s->cancel_at > 0 && s->calls >= s->cancel_at;
}

static void test_ipopt_progress_and_cancel(void **state) {
  NlpProblem *P = hs71_problem();
  double z[4] = {1, 5, 5, 1};
  Sink s = {0, 0, ""};
  NlpSolveOptions so = {.progress = sink, .progress_ud = &s};
  NlpResult r = {.z = z};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  assert_int_equal(s.calls, r.iter + 1); /* iteration 0 included */
  assert_non_null(strstr(s.line, "obj  1.7014017e+01"));
  double z2[4] = {1, 5, 5, 1};
  Sink s2 = {0, 3, ""};
  so.progress_ud = &s2;
  NlpResult r2 = {.z = z2};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r2), NLP_CANCELLED);
  assert_string_equal(r2.message, "cancelled");
  volatile int flag = 1;
  NlpSolveOptions so3 = {.cancel = &flag};
  double z3[4] = {1, 5, 5, 1};
  NlpResult r3 = {.z = z3};
  assert_int_equal(nlp_solve_ipopt(P, &so3, &r3), NLP_CANCELLED);
  nlp_free(P);
}

static void test_ipopt_limits_and_bad_options(void **state) {
  NlpProblem *P = hs71_problem();
  double z[4] = {1, 5, 5, 1};
  NlpOption o1[] = {{"max_iter", "2"}};
  NlpSolveOptions so = {.options = o1, .n_options = 1};
  NlpResult r = {.z = z};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_MAX_ITER);
  assert_non_null(strstr(r.message, "iteration limit reached"));
  double z2[4] = {1, 5, 5, 1};
  NlpSolveOptions so2 = {.max_wall_s = 1e-12};
  NlpResult r2 = {.z = z2};
  assert_int_equal(nlp_solve_ipopt(P, &so2, &r2), NLP_TIME_LIMIT);
  assert_non_null(strstr(r2.message, "wall-time limit reached"));
  NlpOption o3[] = {{"no_such_option", "3"}};
  NlpSolveOptions so3 = {.options = o3, .n_options = 1};
  double z3[4] = {1, 5, 5, 1};
  NlpResult r3 = {.z = z3};
  assert_int_equal(nlp_solve_ipopt(P, &so3, &r3), NLP_INVALID);
  assert_non_null(strstr(r3.message, "'no_such_option'"));
  NlpOption o4[] = {{"max_iter", "2.5"}};
  NlpSolveOptions so4 = {.options = o4, .n_options = 1};
  NlpResult r4 = {.z = z3};
  assert_int_equal(nlp_solve_ipopt(P, &so4, &r4), NLP_INVALID);
  assert_non_null(strstr(r4.message, "expects an integer"));
  /* limited-memory and other options of each type pass through */
  NlpOption o5[] = {{"hessian_approximation", "limited-memory"}, {"tol", "1e-9"},
                    {"mu_strategy", "adaptive"}, {"linear_solver", "mumps"},
                    {"max_iter", "200"}};
  NlpSolveOptions so5 = {.options = o5, .n_options = 5};
  double z5[4] = {1, 5, 5, 1};
  NlpResult r5 = {.z = z5};
  assert_int_equal(nlp_solve_ipopt(P, &so5, &r5), NLP_CONVERGED);
  assert_true(fabs(r5.obj - HS071_F) < 1e-6);
  nlp_free(P);
}

/* A local function that fails recoverably away from the optimum: IPOPT backtracks. Fatal
 * failure stops the solve with an evaluation error. */
static int fatal_eval(void *ctx, const double *x, double *o) { return -1; }
static void test_ipopt_fatal_callback_is_eval_error(void **state) {
  NlpFn f = rb_fn;
  f.eval = fatal_eval;
  NlpProblem *P = whole(&f, 0);
  double z[2] = {-1.2, 1};
  NlpResult r = {.z = z};
  int st = nlp_solve_ipopt(P, NULL, &r);
  assert_true(st < 0);
  nlp_free(P);
}

/* ---- assembly: derivatives through affine maps agree with finite differences ----------- */
static void test_assembly_affine_maps_match_finite_differences(void **state) {
  enum { N = 6, M = 4 };
  NlpProblem *P = nlp_new(N, M);
  int rows[3] = {NLP_ROW_OBJ, 0, 1};
  double scl[3] = {1.5, 2.0, -0.5};
  int b = nlp_add_block(P, &hs71_fn, rows, scl, "hs");
  /* instance 0: inputs use z0..z3 with repeats; instance 1: shifted, constant offsets */
  int ptr0[] = {0, 2, 3, 5, 6}, var0[] = {0, 1, 1, 0, 2, 0};
  double coef0[] = {1.0, 0.5, 2.0, -1.0, 0.7, 3.0}, b0[] = {0.1, 0.2, -0.3, 0.4};
  NlpInMap m0 = {b0, ptr0, var0, coef0};
  assert_int_equal(nlp_add_instance(P, b, 0, 2.0, &m0, 0), 0);
  int ptr1[] = {0, 1, 2, 4, 5}, var1[] = {3, 4, 5, 2, 5};
  double coef1[] = {1.0, -2.0, 0.3, 0.9, 1.1}, b1[] = {1.0, 0, 0.5, 0};
  NlpInMap m1 = {b1, ptr1, var1, coef1};
  assert_int_equal(nlp_add_instance(P, b, 2, 0.5, &m1, 1), 0);
  HlError err = {0};
  assert_int_equal(nlp_finalize(P, &err), 0);
  double z[N] = {0.3, -0.7, 1.1, 0.4, 0.9, -0.2};
  double lam[M] = {0.3, -1.2, 0.8, 2.0}, sigma = 0.7;
  int nj = nlp_jac_nnz(P), nh = nlp_hess_nnz(P);
  const int *jr, *jc, *hr, *hc;
  nlp_jac_pattern(P, &jr, &jc);
  nlp_hess_pattern(P, &hr, &hc);
  double jac[64], hess[64], grad[N];
  assert_true(nj <= 64 && nh <= 64);
  assert_int_equal(nlp_eval_jac(P, z, jac), 0);
  assert_int_equal(nlp_eval_grad(P, z, grad), 0);
  assert_int_equal(nlp_eval_hess(P, z, sigma, lam, hess), 0);
  double Jd[M][N] = {{0}}, Hd[N][N] = {{0}};
  for (int e = 0; e < nj; e++) Jd[jr[e]][jc[e]] = jac[e];
  for (int e = 0; e < nh; e++) Hd[hr[e]][hc[e]] = hess[e];
  const double eps = 1e-6;
  for (int i = 0; i < N; i++) {
    double zp[N], zm[N], gp[M], gm[M], fp, fm, grp[N], grm[N], Jp[64], Jm[64];
    memcpy(zp, z, sizeof z);
    memcpy(zm, z, sizeof z);
    zp[i] += eps;
    zm[i] -= eps;
    nlp_eval_g(P, zp, gp);
    nlp_eval_g(P, zm, gm);
    nlp_eval_f(P, zp, &fp);
    nlp_eval_f(P, zm, &fm);
    assert_true(fabs((fp - fm) / (2 * eps) - grad[i]) < 1e-6 * (1 + fabs(grad[i])));
    for (int r = 0; r < M; r++)
      assert_true(fabs((gp[r] - gm[r]) / (2 * eps) - Jd[r][i]) < 1e-6 * (1 + fabs(Jd[r][i])));
    /* Hessian column i from differences of the Lagrangian gradient */
    nlp_eval_grad(P, zp, grp);
    nlp_eval_grad(P, zm, grm);
    nlp_eval_jac(P, zp, Jp);
    nlp_eval_jac(P, zm, Jm);
    double col[N];
    for (int k = 0; k < N; k++) col[k] = sigma * (grp[k] - grm[k]) / (2 * eps);
    for (int e = 0; e < nj; e++) col[jc[e]] += lam[jr[e]] * (Jp[e] - Jm[e]) / (2 * eps);
    for (int k = 0; k < N; k++) {
      double h = k >= i ? Hd[k][i] : Hd[i][k];
      assert_true(fabs(col[k] - h) < 1e-5 * (1 + fabs(h)));
    }
  }
  char buf[128];
  nlp_describe_row(P, 3, buf, sizeof buf);
  assert_string_equal(buf, "constraint 'hs' output 'sum_of_squares' at node 1");
  nlp_free(P);
}

static void test_finalize_rejects_bad_maps(void **state) {
  NlpProblem *P = nlp_new(2, 1);
  int rows[3] = {NLP_ROW_OBJ, 0, 0};
  int b = nlp_add_block(P, &hs71_fn, rows, NULL, "hs");
  int ptr[] = {0, 1, 1, 1, 1}, var[] = {7};
  double coef[] = {1};
  NlpInMap m = {NULL, ptr, var, coef};
  assert_int_equal(nlp_add_instance(P, b, 0, 1, &m, 0), 0);
  HlError err = {0};
  assert_true(nlp_finalize(P, &err) < 0);
  assert_non_null(strstr(err.msg, "refers to variable 7"));
  nlp_free(P);
  P = nlp_new(2, 3);
  b = nlp_add_block(P, &hs71_fn, rows, NULL, "hs");
  var[0] = 1;
  assert_int_equal(nlp_add_instance(P, b, 0, 1, &m, 0), 0);
  assert_true(nlp_finalize(P, &err) < 0);
  assert_non_null(strstr(err.msg, "row 1 is produced by no block"));
  nlp_free(P);
  assert_null(nlp_new(-1, 0));
}

/* ---- NLopt ------------------------------------------------------------------------------ */
static void test_nlopt_slsqp_hs071(void **state) {
  NlpProblem *P = hs71_problem();
  double z[4] = {1, 5, 5, 1};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"xtol_rel", "1e-12"}, {"ftol_rel", "1e-14"}, {"maxeval", "500"}};
  NlpSolveOptions so = {.options = o, .n_options = 3};
  int st = nlp_solve_nlopt(P, "slsqp", &so, &r);
  assert_true(st >= 0);
  assert_true(fabs(r.obj - HS071_F) < 1e-6);
  assert_true(r.inf_pr < 1e-6);
  nlp_free(P);
}

static void test_nlopt_mma_hs035(void **state) {
  NlpProblem *P = hs35_problem();
  double z[3] = {0.5, 0.5, 0.5};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"xtol_rel", "1e-10"}, {"maxeval", "2000"}};
  NlpSolveOptions so = {.options = o, .n_options = 2};
  int st = nlp_solve_nlopt(P, "mma", &so, &r);
  assert_true(st >= 0);
  assert_true(fabs(r.obj - 1.0 / 9) < 1e-6);
  nlp_free(P);
}

static void test_nlopt_bobyqa_rosenbrock_and_errors(void **state) {
  NlpProblem *P = whole(&rb_fn, 0);
  for (int i = 0; i < 2; i++) {
    nlp_zl(P)[i] = -5;
    nlp_zu(P)[i] = 5;
  }
  double z[2] = {-1.2, 1};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"xtol_rel", "1e-12"}, {"maxeval", "5000"}};
  NlpSolveOptions so = {.options = o, .n_options = 2};
  int st = nlp_solve_nlopt(P, "bobyqa", &so, &r);
  assert_true(st >= 0);
  assert_true(fabs(z[0] - 1) < 1e-5 && fabs(z[1] - 1) < 1e-5);
  assert_int_equal(nlp_solve_nlopt(P, "simplex", &so, &r), NLP_INVALID);
  assert_non_null(strstr(r.message, "unknown algorithm 'simplex'"));
  nlp_free(P);
  /* bobyqa with constraints is a user error, not a silent drop */
  P = hs71_problem();
  double z2[4] = {1, 5, 5, 1};
  NlpResult r2 = {.z = z2};
  assert_int_equal(nlp_solve_nlopt(P, "bobyqa", NULL, &r2), NLP_INVALID);
  assert_non_null(strstr(r2.message, "bound constraints only"));
  nlp_free(P);
}

/* HS071 written as expressions: gradient, Jacobian and Hessian come from the graph; the
 * constant 25 is a parameter, changed between solves. */
static void test_nlp_from_sx_hs071_with_parameter(void **state) {
  SxGraph *g = sx_graph_new();
  Sx x[4], p;
  sx_sym_vec(g, "x", 4, x);
  p = sx_sym(g, "pmin");
  Sx f = sx_add(sx_mul(sx_mul(x[0], x[3]), sx_add(sx_add(x[0], x[1]), x[2])), x[2]);
  Sx gg[2] = {sx_sub(sx_mul(sx_mul(x[0], x[1]), sx_mul(x[2], x[3])), p),
              sx_add(sx_add(sx_sq(x[0]), sx_sq(x[1])), sx_add(sx_sq(x[2]), sx_sq(x[3])))};
  HlError err = {0};
  double pv = 25;
  NlpProblem *P = nlp_from_sx(4, x, 1, &p, &pv, f, 2, gg, &err);
  assert_non_null(P);
  sx_graph_free(g); /* the problem keeps its compiled functions */
  for (int i = 0; i < 4; i++) {
    nlp_zl(P)[i] = 1;
    nlp_zu(P)[i] = 5;
  }
  nlp_gl(P)[0] = 0;
  nlp_gu(P)[0] = NLP_INF;
  nlp_gl(P)[1] = nlp_gu(P)[1] = 40;
  double z[4] = {1, 5, 5, 1};
  NlpResult r = {.z = z};
  NlpOption o[] = {{"tol", "1e-10"}, {"bound_relax_factor", "0"}};
  NlpSolveOptions so = {.options = o, .n_options = 2};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r), NLP_CONVERGED);
  assert_true(fabs(r.obj - HS071_F) < 1e-9);
  assert_int_equal(nlp_hess_nnz(P), 10);
  { /* derivatives from the graph equal the hand-coded ones (same patterns, same order) */
    NlpProblem *Q = hs71_problem();
    HlError e2 = {0};
    assert_int_equal(nlp_finalize(Q, &e2), 0);
    double zz[4] = {1.3, 4.1, 3.7, 1.2}, lam[2] = {0.7, -0.4}, hp[10], hq[10], jp[8], jq[8];
    double gp[4], gq[4];
    nlp_eval_hess(P, zz, 1.3, lam, hp);
    nlp_eval_hess(Q, zz, 1.3, lam, hq);
    nlp_eval_jac(P, zz, jp);
    nlp_eval_jac(Q, zz, jq);
    nlp_eval_grad(P, zz, gp);
    nlp_eval_grad(Q, zz, gq);
    assert_int_equal(nlp_jac_nnz(P), 8);
    assert_int_equal(nlp_jac_nnz(Q), 8);
    for (int i = 0; i < 10; i++) assert_true(fabs(hp[i] - hq[i]) < 1e-12 * (1 + fabs(hq[i])));
    for (int i = 0; i < 8; i++) assert_true(fabs(jp[i] - jq[i]) < 1e-12 * (1 + fabs(jq[i])));
    for (int i = 0; i < 4; i++) assert_true(fabs(gp[i] - gq[i]) < 1e-12 * (1 + fabs(gq[i])));
    nlp_free(Q);
  }
  /* a looser product bound: the optimum moves */
  assert_int_equal(nlp_set_param(P, 0, 20), 0);
  double z2[4] = {1, 5, 5, 1};
  NlpResult r2 = {.z = z2};
  assert_int_equal(nlp_solve_ipopt(P, &so, &r2), NLP_CONVERGED);
  assert_true(r2.obj < r.obj - 0.1);
  nlp_free(P);
  /* a free symbol is a clear error */
  g = sx_graph_new();
  sx_sym_vec(g, "x", 4, x);
  Sx q = sx_sym(g, "q");
  assert_null(nlp_from_sx(4, x, 0, NULL, NULL, sx_mul(x[0], q), 0, NULL, &err));
  assert_non_null(strstr(err.msg, "nlp: building 'nlp' from expressions failed"));
  sx_graph_free(g);
}

/* Allocation k fails, for every k: building and finalizing report an error cleanly and leak
 * nothing (ASan's leak check). */
static void test_nlp_build_survives_every_allocation_failure(void **state) {
  int failures = 0;
  for (long k = 1; k < 200; k++) {
    hl_alloc_fail_at(k);
    NlpProblem *P = nlp_new(4, 2);
    int ok = P != NULL;
    if (ok) {
      int rows[3] = {NLP_ROW_OBJ, 0, 1};
      int b = nlp_add_block(P, &hs71_fn, rows, NULL, "hs");
      int ptr[] = {0, 1, 2, 3, 4}, var[] = {0, 1, 2, 3};
      double coef[] = {1, 1, 1, 1};
      NlpInMap m = {NULL, ptr, var, coef};
      HlError err = {0};
      ok = b >= 0 && nlp_add_instance(P, b, 0, 1, &m, 0) == 0;
      if (ok && nlp_finalize(P, &err) != 0) {
        ok = 0;
        assert_non_null(strstr(err.msg, "out of memory"));
        hl_alloc_fail_at(0);
        assert_int_equal(nlp_finalize(P, &err), 0); /* and it can be retried */
      }
    }
    hl_alloc_fail_at(0);
    failures += !ok;
    nlp_free(P);
    if (ok && k > 20) break; /* past the last allocation: everything succeeded */
  }
  assert_true(failures > 10);
}

static void test_status_names_and_messages(void **state) {
  assert_string_equal(nlp_status_name(NLP_MAX_ITER), "NLP_MAX_ITER");
  assert_string_equal(nlp_status_message(NLP_CONVERGED), "converged");
  assert_string_equal(nlp_status_message(12345), "unknown status");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ipopt_hs071_optimum),
      cmocka_unit_test(test_ipopt_rosenbrock_optimum),
      cmocka_unit_test(test_ipopt_chained_rosenbrock_blocks),
      cmocka_unit_test(test_ipopt_hs035_optimum),
      cmocka_unit_test(test_ipopt_hs006_equality),
      cmocka_unit_test(test_ipopt_infeasible_reports_constraint),
      cmocka_unit_test(test_ipopt_progress_and_cancel),
      cmocka_unit_test(test_ipopt_limits_and_bad_options),
      cmocka_unit_test(test_ipopt_fatal_callback_is_eval_error),
      cmocka_unit_test(test_assembly_affine_maps_match_finite_differences),
      cmocka_unit_test(test_finalize_rejects_bad_maps),
      cmocka_unit_test(test_nlopt_slsqp_hs071),
      cmocka_unit_test(test_nlopt_mma_hs035),
      cmocka_unit_test(test_nlopt_bobyqa_rosenbrock_and_errors),
      cmocka_unit_test(test_nlp_from_sx_hs071_with_parameter),
      cmocka_unit_test(test_nlp_build_survives_every_allocation_failure),
      cmocka_unit_test(test_status_names_and_messages),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
