/* test_sx_ops.c: every op — value against libm, first and second derivatives (as gradient and
 * Hessian functions) against central finite differences, at random points and near the points
 * where an op is singular but defined. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/sx.h"
#include "test_sx_random.h"

typedef Sx (*Build)(Sx a, Sx b);
typedef double (*Ref)(double a, double b);

#define OP1(name, expr_sx, expr_c)                          \
  static Sx b_##name(Sx a, Sx b) { (void)b; return expr_sx; } \
  static double r_##name(double a, double b) { (void)b; return expr_c; }
#define OP2(name, expr_sx, expr_c)                \
  static Sx b_##name(Sx a, Sx b) { return expr_sx; } \
  static double r_##name(double a, double b) { return expr_c; }

OP1(neg, sx_neg(a), -a)
OP1(sq, sx_sq(a), a * a)
OP1(sqrt, sx_sqrt(a), sqrt(a))
OP1(exp, sx_exp(a), exp(a))
OP1(log, sx_log(a), log(a))
OP1(sin, sx_sin(a), sin(a))
OP1(cos, sx_cos(a), cos(a))
OP1(tan, sx_tan(a), tan(a))
OP1(asin, sx_asin(a), asin(a))
OP1(acos, sx_acos(a), acos(a))
OP1(atan, sx_atan(a), atan(a))
OP1(sinh, sx_sinh(a), sinh(a))
OP1(cosh, sx_cosh(a), cosh(a))
OP1(tanh, sx_tanh(a), tanh(a))
OP1(asinh, sx_asinh(a), asinh(a))
OP1(erf, sx_erf(a), erf(a))
OP1(fabs, sx_fabs(a), fabs(a))
OP1(powc3, sx_powc(a, 3), pow(a, 3))
OP1(powcm2, sx_powc(a, -2), pow(a, -2))
OP1(powch, sx_powc(a, 1.5), pow(a, 1.5))
OP1(sign, sx_mul(sx_sign(a), a), (double)((a > 0) - (a < 0)) * a)
OP2(add, sx_add(a, b), a + b)
OP2(sub, sx_sub(a, b), a - b)
OP2(mul, sx_mul(a, b), a * b)
OP2(div, sx_div(a, b), a / b)
OP2(pow, sx_pow(a, b), pow(a, b))
OP2(atan2, sx_atan2(a, b), atan2(a, b))
OP2(fmin, sx_fmin(a, b), fmin(a, b))
OP2(fmax, sx_fmax(a, b), fmax(a, b))
OP2(ifelse, sx_if_else(sx_lt(a, b), sx_mul(a, sx_sq(b)), sx_sin(sx_mul(a, b))), a < b ? a * b * b : sin(a * b))
OP2(cmp, sx_add(sx_add(sx_le(a, b), sx_mulc(sx_ge(a, b), 2)), sx_add(sx_mulc(sx_eq(a, b), 4), sx_mulc(sx_ne(a, b), 8))),
    (a <= b) + 2.0 * (a >= b) + 4.0 * (a == b) + 8.0 * (a != b))
OP2(logic, sx_mul(sx_add(sx_and(a, b), sx_mulc(sx_or(a, b), 2)), sx_add(sx_not(a), a)),
    ((a != 0 && b != 0) + 2.0 * (a != 0 || b != 0)) * ((a == 0) + a))
/* if_else must not leak a NaN from the branch not taken */
OP2(ifnan, sx_if_else(sx_gt(a, sx_c(a, 0)), sx_sqrt(a), sx_mul(b, b)), a > 0 ? sqrt(a) : b * b)

typedef struct {
  const char *name;
  Build b;
  Ref r;
  int nargs;
  double lo, hi;  /* random points in [lo, hi] (both arguments) */
  double pts[6][3]; /* special points (a, b, scale of the FD step), scale 0 ends */
} OpCase;

#define R(n) b_##n, r_##n
static const OpCase cases[] = {
    {"neg", R(neg), 1, -3, 3, {{0}}},
    {"sq", R(sq), 1, -3, 3, {{0, 0, 1}}},
    {"sqrt", R(sqrt), 1, 0.1, 4, {{1e-8, 0, 1e-9}, {1e-4, 0, 1e-5}}},
    {"exp", R(exp), 1, -3, 3, {{0}}},
    {"log", R(log), 1, 0.1, 5, {{1e-3, 0, 1e-4}}},
    {"sin", R(sin), 1, -4, 4, {{0}}},
    {"cos", R(cos), 1, -4, 4, {{0}}},
    {"tan", R(tan), 1, -1.4, 1.4, {{1.5607963, 0, 1e-3}, {-1.5607963, 0, 1e-3}}},
    {"asin", R(asin), 1, -0.9, 0.9, {{0.999, 0, 1e-4}, {-0.999, 0, 1e-4}}},
    {"acos", R(acos), 1, -0.9, 0.9, {{0.999, 0, 1e-4}, {-0.999, 0, 1e-4}}},
    {"atan", R(atan), 1, -5, 5, {{0}}},
    {"sinh", R(sinh), 1, -3, 3, {{0}}},
    {"cosh", R(cosh), 1, -3, 3, {{0}}},
    {"tanh", R(tanh), 1, -3, 3, {{0}}},
    {"asinh", R(asinh), 1, -5, 5, {{0}}},
    {"erf", R(erf), 1, -2.5, 2.5, {{0}}},
    {"fabs", R(fabs), 1, 0.1, 3, {{-0.5, 0, 0.1}, {1e-6, 0, 1e-7}, {-1e-6, 0, 1e-7}}},
    {"pow_const_3", R(powc3), 1, -2, 2, {{-1.3, 0, 1}, {-1e-3, 0, 1e-3}}},
    {"pow_const_-2", R(powcm2), 1, 0.2, 2, {{-1.3, 0, 1}, {-0.05, 0, 0.01}}},
    {"pow_const_1.5", R(powch), 1, 0.1, 3, {{1e-6, 0, 1e-7}}},
    {"sign", R(sign), 1, 0.1, 3, {{-2, 0, 1}}},
    {"add", R(add), 2, -3, 3, {{0}}},
    {"sub", R(sub), 2, -3, 3, {{0}}},
    {"mul", R(mul), 2, -3, 3, {{0}}},
    {"div", R(div), 2, 0.2, 3, {{1, -0.2, 0.02}, {-2, 1e-3, 1e-4}}},
    {"pow", R(pow), 2, 0.2, 3, {{1e-3, 2.5, 1e-4}, {0.5, -1.5, 0.1}}},
    {"atan2", R(atan2), 2, -3, 3,
     {{1, 1, 1}, {1, -1, 1}, {-1, -1, 1}, {-1, 1, 1}, {1e-3, -1, 1e-4}, {-1e-3, -1, 1e-4}}},
    {"fmin", R(fmin), 2, -3, 3, {{1, 2, 0.1}, {2, 1, 0.1}}},
    {"fmax", R(fmax), 2, -3, 3, {{1, 2, 0.1}, {2, 1, 0.1}}},
    {"if_else", R(ifelse), 2, -2, 2, {{0.5, 1, 0.1}, {1, 0.5, 0.1}}},
    {"comparisons", R(cmp), 2, -2, 2, {{1, 1.5, 0.1}}},
    {"logic", R(logic), 2, -2, 2, {{0.5, 1, 0.1}, {-1, 2, 0.1}}},
    {"if_else_nan_branch", R(ifnan), 2, -2, 2, {{-1, 0.5, 0.1}, {2, 3, 0.1}}},
};

typedef struct {
  SxFunc *f, *g, *h;
  double w[512];
} Fns;

static double fval(Fns *F, const double *x) {
  double y;
  const double *in[1] = {x};
  double *out[1] = {&y};
  sx_func_eval(F->f, in, out, F->w);
  return y;
}
static void grad(Fns *F, const double *x, double *gr) {
  const double *in[1] = {x};
  double *out[1] = {gr};
  sx_func_eval(F->g, in, out, F->w);
}

/* central difference with one Richardson step: error O(h^4) */
static double fd1(Fns *F, const double *x, int k, double h) {
  double xp[2] = {x[0], x[1]}, d[2];
  for (int s = 0; s < 2; s++) {
    double hh = s ? h / 2 : h;
    xp[k] = x[k] + hh;
    double fp = fval(F, xp);
    xp[k] = x[k] - hh;
    double fm = fval(F, xp);
    xp[k] = x[k];
    d[s] = (fp - fm) / (2 * hh);
  }
  return (4 * d[1] - d[0]) / 3;
}
static double fd2(Fns *F, const double *x, int i, int k, double h) { /* d grad_i / d x_k */
  double xp[2] = {x[0], x[1]}, d[2], gp[2], gm[2];
  for (int s = 0; s < 2; s++) {
    double hh = s ? h / 2 : h;
    xp[k] = x[k] + hh;
    grad(F, xp, gp);
    xp[k] = x[k] - hh;
    grad(F, xp, gm);
    xp[k] = x[k];
    d[s] = (gp[i] - gm[i]) / (2 * hh);
  }
  return (4 * d[1] - d[0]) / 3;
}

static double worst_rel;
static void check_close(const char *what, const char *op, const double *x, double got, double want) {
  double err = fabs(got - want) / fmax(fabs(want), 1.0);
  if (err > worst_rel) worst_rel = err;
  if (!(err < 1e-6)) {
    print_error("%s of %s at (%g, %g): got %.12g, finite differences %.12g\n", what, op, x[0], x[1], got, want);
    fail();
  }
}

static void check_point(Fns *F, const OpCase *c, const double *x, double scale) {
  double want = c->r(x[0], x[1]), got = fval(F, x);
  if (!(got == want || fabs(got - want) <= 1e-15 * fabs(want))) {
    print_error("value of %s at (%g, %g): %.17g, libm %.17g\n", c->name, x[0], x[1], got, want);
    fail();
  }
  double gr[2], h = 1e-3 * scale;
  grad(F, x, gr);
  double hv[3];
  const double *in[2] = {x, (double[]){1.0}};
  double *out[1] = {hv};
  sx_func_eval(F->h, in, out, F->w);
  const SxCsc *hp = sx_func_out_sparsity(F->h, 0);
  for (int k = 0; k < c->nargs; k++) {
    check_close("derivative", c->name, x, gr[k], fd1(F, x, k, h));
    for (int i = k; i < c->nargs; i++) {
      long p = sx_csc_find(hp, (uint32_t)i, (uint32_t)k);
      double hik = p < 0 ? 0.0 : hv[p];
      check_close("second derivative", c->name, x, hik, fd2(F, x, i, k, h));
    }
  }
}

static void test_sx_every_op_against_finite_differences(void **state) {
  (void)state;
  Rng rng = {12345};
  int npoints = 0;
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    const OpCase *oc = &cases[c];
    SxGraph *g = sx_graph_new();
    Sx x[2];
    sx_sym_vec(g, "x", 2, x);
    Sx y = oc->b(x[0], x[1]);
    Fns F;
    HlError err = {0};
    F.f = sx_func_new(oc->name, 1, &(SxVec){"x", 2, x}, 1, &(SxVec){"y", 1, &y}, &err);
    assert_non_null(F.f);
    F.g = sx_func_gradient(F.f, 0, 0, &err);
    F.h = sx_func_hessian(F.f, 0, 0, &err);
    assert_non_null(F.g);
    assert_non_null(F.h);
    assert_true(sx_func_work(F.f) < 512 && sx_func_work(F.g) < 512 && sx_func_work(F.h) < 512);
    for (int k = 0; k < 20; k++, npoints++) {
      double xv[2] = {rng_unif(&rng, oc->lo, oc->hi), rng_unif(&rng, oc->lo, oc->hi)};
      if (oc->b == b_fmin || oc->b == b_fmax || oc->b == b_ifelse || oc->b == b_cmp)
        if (fabs(xv[0] - xv[1]) < 0.05) xv[1] += 0.1; /* stay off the switching line */
      if (oc->b == b_ifnan && fabs(xv[0]) < 0.05) xv[0] += 0.1;
      check_point(&F, oc, xv, 1.0);
    }
    for (int k = 0; k < 6 && oc->pts[k][2] > 0; k++, npoints++) check_point(&F, oc, oc->pts[k], oc->pts[k][2]);
    sx_func_free(F.f);
    sx_func_free(F.g);
    sx_func_free(F.h);
    sx_graph_free(g);
  }
  printf("every op: %d points, worst relative error against finite differences %.2e\n", npoints, worst_rel);
}

/* Where an op has a kink we use one-sided conventions; check them exactly. */
static void test_sx_derivative_conventions_at_kinks(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[2];
  sx_sym_vec(g, "x", 2, x);
  Sx y[3] = {sx_fabs(x[0]), sx_fmin(x[0], x[1]), sx_fmax(x[0], x[1])};
  SxFunc *f = sx_func_new("k", 1, &(SxVec){"x", 2, x}, 1, &(SxVec){"y", 3, y}, NULL);
  SxFunc *J = sx_func_jacobian(f, 0, 0, NULL);
  assert_non_null(J);
  double xv[2] = {0.0, 0.0}, jv[8], w[128];
  const double *in[1] = {xv};
  double *out[1] = {jv};
  sx_func_eval(J, in, out, w);
  const SxCsc *p = sx_func_out_sparsity(J, 0);
  assert_true(jv[sx_csc_find(p, 0, 0)] == 0.0); /* |x|' = sign(0) = 0 */
  assert_true(jv[sx_csc_find(p, 1, 0)] == 1.0 && jv[sx_csc_find(p, 1, 1)] == 0.0); /* ties: first */
  assert_true(jv[sx_csc_find(p, 2, 0)] == 1.0 && jv[sx_csc_find(p, 2, 1)] == 0.0);
  sx_func_free(J);
  sx_func_free(f);
  /* comparison values at equality (the derivative there is not tested: it is a jump) */
  Sx c = b_cmp(x[0], x[1]);
  f = sx_func_new("cmp", 1, &(SxVec){"x", 2, x}, 1, &(SxVec){"c", 1, &c}, NULL);
  double cv, eq[2] = {1.25, 1.25};
  in[0] = eq;
  out[0] = &cv;
  sx_func_eval(f, in, out, w);
  assert_true(cv == 1 + 2 + 4);
  sx_func_free(f);
  sx_graph_free(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sx_every_op_against_finite_differences),
      cmocka_unit_test(test_sx_derivative_conventions_at_kinks),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
