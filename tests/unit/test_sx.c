/* test_sx.c: expression graph building, simplification, functions, symbolic calls, batches,
 * vector helpers and clean failure on every allocation. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/sx.h"
#include "test_sx_chain.h"

static double eval1(SxFunc *f, const double *x) {
  double w[4096], y = 0;
  assert_true(sx_func_work(f) <= 4096);
  const double *in[4] = {x, x, x, x};
  double *out[1] = {&y};
  sx_func_eval(f, in, out, w);
  return y;
}

static void test_sx_hash_consing_shares_equal_nodes(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x = sx_sym(g, "x"), y = sx_sym(g, "y");
  Sx a = sx_mul(sx_sin(x), y), b = sx_mul(y, sx_sin(x));
  assert_true(sx_equal(a, b)); /* commutative operands are sorted */
  uint32_t n = sx_graph_size(g);
  Sx c = sx_add(sx_mul(sx_sin(x), y), sx_cos(x));
  assert_int_equal(sx_graph_size(g), n + 2); /* only cos and + are new */
  assert_false(sx_equal(sx_sym(g, "x"), x)); /* symbols are never merged, even with one name */
  assert_true(sx_equal(sx_num(g, 2.5), sx_num(g, 2.5)));
  assert_false(sx_equal(sx_num(g, 0.0), sx_num(g, -0.0))); /* constants keyed by their bits */
  (void)c;
  assert_int_equal(sx_graph_status(g), HL_OK);
  sx_graph_free(g);
}

static void test_sx_simplification_rules(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x = sx_sym(g, "x"), zero = sx_num(g, 0), one = sx_num(g, 1);
  double v;
  assert_true(sx_equal(sx_add(x, zero), x));
  assert_true(sx_equal(sx_add(zero, x), x));
  assert_true(sx_equal(sx_mul(x, one), x));
  assert_true(sx_is_const(sx_mul(x, zero), &v) && v == 0);
  assert_true(sx_is_const(sx_sub(x, x), &v) && v == 0);
  assert_true(sx_equal(sx_neg(sx_neg(x)), x));
  assert_true(sx_equal(sx_div(x, one), x));
  assert_true(sx_is_const(sx_add(sx_num(g, 2), sx_num(g, 3)), &v) && v == 5); /* folding */
  assert_true(sx_is_const(sx_sin(sx_num(g, 0.5)), &v) && v == sin(0.5));
  assert_true(sx_equal(sx_powc(x, 1), x));
  assert_true(sx_equal(sx_powc(x, 2), sx_sq(x)));
  assert_true(sx_equal(sx_mul(x, x), sx_sq(x)));
  assert_true(sx_equal(sx_if_else(sx_num(g, 1), x, sx_sin(x)), x));
  assert_true(sx_equal(sx_if_else(sx_num(g, 0), x, sx_sin(x)), sx_sin(x)));
  char buf[64];
  sx_print(sx_add(x, sx_sin(x)), buf, sizeof buf);
  assert_string_equal(buf, "(x+sin(x))");
  sx_graph_free(g);
}

static void test_sx_mixed_graphs_are_a_sticky_error(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new(), *h = sx_graph_new();
  Sx x = sx_sym(g, "x"), y = sx_sym(h, "y");
  Sx bad = sx_add(x, y);
  assert_false(sx_valid(bad));
  assert_false(sx_valid(sx_sin(bad))); /* invalid propagates like NaN */
  assert_int_equal(sx_graph_status(g), HL_ERR_GRAPH);
  assert_non_null(strstr(sx_graph_error(g), "two different graphs"));
  HlError err = {0};
  SxFunc *f = sx_func_new("f", 1, &(SxVec){"x", 1, &x}, 1, &(SxVec){"y", 1, &x}, &err);
  assert_null(f);
  assert_int_equal(err.code, HL_ERR_GRAPH);
  sx_graph_free(g);
  sx_graph_free(h);
}

static void test_sx_func_new_reports_bad_inputs(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x = sx_sym(g, "x"), p = sx_sym(g, "p");
  Sx e = sx_mul(x, p);
  HlError err = {0};
  assert_null(sx_func_new("f", 1, &(SxVec){"x", 1, &x}, 1, &(SxVec){"y", 1, &e}, &err));
  assert_int_equal(err.code, HL_ERR_REF);
  assert_string_equal(err.msg, "sx_func_new 'f': output 'y'[0] depends on symbol 'p', which is not an input");
  Sx xx[2] = {x, x};
  assert_null(sx_func_new("f", 1, &(SxVec){"x", 2, xx}, 1, &(SxVec){"y", 1, &x}, &err));
  assert_string_equal(err.msg, "sx_func_new 'f': symbol 'x' appears twice among the inputs ('x'[1])");
  Sx s = sx_sin(x);
  assert_null(sx_func_new("f", 1, &(SxVec){"x", 1, &s}, 1, &(SxVec){"y", 1, &x}, &err));
  assert_string_equal(err.msg, "sx_func_new 'f': input 'x'[0] must be a symbol, got sin(x)");
  SxFunc *f = sx_func_new("f", 1, &(SxVec){"x", 1, &x}, 1, &(SxVec){"y", 1, &s}, &err);
  assert_null(sx_func_jacobian(f, 1, 0, &err));
  assert_int_equal(err.code, HL_ERR_INPUT);
  assert_null(sx_func_gradient(f, 0, 3, &err));
  sx_func_free(f);
  sx_graph_free(g);
}

static void test_sx_eval_named_vectors_null_inputs_and_outputs(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[2], p;
  sx_sym_vec(g, "x", 2, x);
  p = sx_sym(g, "p");
  Sx o1[2] = {sx_add(x[0], p), sx_mul(x[1], p)}, o2 = sx_num(g, 7.0), o3[1] = {x[1]};
  SxVec in[2] = {{"x", 2, x}, {"p", 1, &p}};
  SxVec out[3] = {{"a", 2, o1}, {"c", 1, &o2}, {"x1", 1, o3}};
  HlError err = {0};
  SxFunc *f = sx_func_new("f", 2, in, 3, out, &err);
  assert_non_null(f);
  sx_graph_free(g); /* the function owns everything it needs */
  assert_int_equal(sx_func_in_index(f, "p"), 1);
  assert_int_equal(sx_func_out_index(f, "c"), 1);
  assert_int_equal(sx_func_out_index(f, "nope"), -1);
  assert_int_equal(sx_func_out_size(f, 0), 2);
  assert_string_equal(sx_func_in_name(f, 0), "x");
  double xv[2] = {2, 3}, pv = 10, a[2] = {-1, -1}, c = -1, x1 = -1, w[64];
  const double *iv[2] = {xv, &pv};
  double *ov[3] = {a, &c, &x1};
  sx_func_eval(f, iv, ov, w);
  assert_true(a[0] == 12 && a[1] == 30 && c == 7 && x1 == 3);
  const double *iz[2] = {xv, NULL}; /* p reads as zero */
  double *oz[3] = {a, NULL, NULL};
  c = -1;
  sx_func_eval(f, iz, oz, w);
  assert_true(a[0] == 2 && a[1] == 0 && c == -1);
  sx_func_free(f);
}

static void test_sx_call_inlines_a_function_into_a_bigger_graph(void **state) {
  (void)state;
  HlError err = {0};
  SxFunc *chain = chain_func(3, &err);
  assert_non_null(chain);
  SxGraph *g = sx_graph_new();
  Sx t = sx_sym(g, "t"), x[9], tau[3];
  for (int i = 0; i < 9; i++) x[i] = sx_mulc(sx_sin(sx_mulc(t, i + 1)), 0.3); /* x(t) */
  const Sx *in[1] = {x};
  Sx *out[1] = {tau};
  assert_int_equal(sx_func_call(chain, g, in, out), HL_OK);
  Sx obj = sx_dot(g, 3, tau, tau);
  SxFunc *F = sx_func_new("F", 1, &(SxVec){"t", 1, &t}, 1, &(SxVec){"obj", 1, &obj}, &err);
  assert_non_null(F);
  double tv = 0.37, xv[9], tv3[3];
  for (int i = 0; i < 9; i++) xv[i] = 0.3 * sin(tv * (i + 1));
  chain_hand(3, xv, tv3);
  double want = tv3[0] * tv3[0] + tv3[1] * tv3[1] + tv3[2] * tv3[2];
  assert_true(fabs(eval1(F, &tv) - want) <= 1e-12 * fabs(want));
  /* and the composition differentiates: d obj / dt against central differences */
  SxFunc *dF = sx_func_gradient(F, 0, 0, &err);
  assert_non_null(dF);
  double h = 1e-5, tp = tv + h, tm = tv - h;
  double fd = (eval1(F, &tp) - eval1(F, &tm)) / (2 * h);
  assert_true(fabs(eval1(dF, &tv) - fd) <= 1e-6 * fabs(fd));
  sx_func_free(dF);
  sx_func_free(F);
  sx_func_free(chain);
  sx_graph_free(g);
}

static void test_sx_substitute_replaces_symbols(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x = sx_sym(g, "x"), y = sx_sym(g, "y");
  Sx e = sx_add(sx_sin(x), sx_mul(x, y));
  Sx val = sx_sq(y), r;
  assert_int_equal(sx_substitute(1, &e, 1, &x, &val, &r), HL_OK);
  assert_true(sx_equal(r, sx_add(sx_sin(sx_sq(y)), sx_mul(sx_sq(y), y))));
  assert_true(sx_depends(e, x) && !sx_depends(r, x) && sx_depends(r, y));
  sx_graph_free(g);
}

static void test_sx_batch_matches_pointwise_with_strides_and_threads(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[2], p;
  sx_sym_vec(g, "x", 2, x);
  p = sx_sym(g, "p");
  Sx o[2] = {sx_mul(sx_sin(x[0]), p), sx_add(sx_exp(x[1]), x[0])};
  SxFunc *f = sx_func_new("f", 2, (SxVec[]){{"x", 2, x}, {"p", 1, &p}}, 1, &(SxVec){"o", 2, o}, NULL);
  assert_non_null(f);
  enum { NP = 101 };
  double X[3 * NP], P = 1.5, Y[2 * NP], Yt[2 * NP], w[4 * 64];
  for (int k = 0; k < 3 * NP; k++) X[k] = 0.01 * k;
  size_t ist[2] = {3, 0}, ost[1] = {2}; /* x padded to stride 3; p shared */
  const double *in[2] = {X, &P};
  double *out[1] = {Y};
  assert_true(sx_func_work(f) <= 64);
  assert_int_equal(sx_func_eval_batch(f, NP, in, ist, out, ost, 1, w), HL_OK);
  double *out2[1] = {Yt};
  assert_int_equal(sx_func_eval_batch(f, NP, in, ist, out2, NULL, 3, w), HL_OK);
  for (int k = 0; k < NP; k++) {
    double want0 = sin(X[3 * k]) * P, want1 = exp(X[3 * k + 1]) + X[3 * k];
    assert_true(Y[2 * k] == want0 && Y[2 * k + 1] == want1);
    assert_true(Yt[2 * k] == want0 && Yt[2 * k + 1] == want1);
  }
  sx_func_free(f);
  sx_graph_free(g);
}

static void test_sx_vector_helpers(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx q = sx_sym(g, "q");
  double ax[3] = {0, 0, 2};
  SxM33 Ra = sx_m33_axis_angle(ax, q), Rz = sx_m33_rotz(q);
  SxM33 RtR = sx_m33_mul(sx_m33_transpose(Ra), Ra);
  Sx outs[27];
  for (int i = 0; i < 9; i++) {
    outs[i] = Ra.m[i / 3][i % 3];
    outs[9 + i] = Rz.m[i / 3][i % 3];
    outs[18 + i] = RtR.m[i / 3][i % 3];
  }
  SxFunc *f = sx_func_new("rot", 1, &(SxVec){"q", 1, &q}, 1, &(SxVec){"R", 27, outs}, NULL);
  double qv = 0.7, o[27], w[256];
  const double *in[1] = {&qv};
  double *out[1] = {o};
  sx_func_eval(f, in, out, w);
  for (int i = 0; i < 9; i++) {
    assert_true(fabs(o[i] - o[9 + i]) < 1e-15);
    assert_true(fabs(o[18 + i] - (i % 4 == 0)) < 1e-15);
  }
  sx_func_free(f);
  /* spatial: power is frame invariant, (X m) . f_B = m . (X^T f_B) */
  Sx s[13];
  sx_sym_vec(g, "s", 13, s);
  SxXf X = sx_xf(sx_m33_rotx(s[0]), sx_v3(s[1], s[2], s[3]));
  SxSV m = sx_sv(sx_v3(s[4], s[5], s[6]), sx_v3(s[7], s[8], s[9]));
  SxSV fb = sx_sv(sx_v3(s[10], s[11], s[12]), sx_v3(s[4], s[12], s[1]));
  Sx d = sx_sub(sx_sv_dot(sx_xf_motion(X, m), fb), sx_sv_dot(m, sx_xf_force_t(X, fb)));
  /* and v x* is minus the dual of v x: (v x m) . f = -m . (v x* f) */
  Sx d2 = sx_add(sx_sv_dot(sx_sv_crossm(m, fb), fb), sx_sv_dot(fb, sx_sv_crossf(m, fb)));
  Sx dd[2] = {d, d2};
  f = sx_func_new("dual", 1, &(SxVec){"s", 13, s}, 1, &(SxVec){"d", 2, dd}, NULL);
  assert_non_null(f);
  double sv[13], r[2];
  for (int i = 0; i < 13; i++) sv[i] = sin(3.1 * i + 1);
  in[0] = sv;
  out[0] = r;
  sx_func_eval(f, in, out, w);
  assert_true(fabs(r[0]) < 1e-14 && fabs(r[1]) < 1e-14);
  sx_func_free(f);
  sx_graph_free(g);
}

/* Fail allocation k = 1, 2, ... through graph building, compilation and differentiation; every
 * failure must come back as a status (ASan's leak check covers "no leak"). */
static void test_sx_every_allocation_failure_is_clean(void **state) {
  (void)state;
  int completed = 0;
  for (long k = 1; k < 4000 && !completed; k++) {
    hl_alloc_fail_at(k);
    HlError err = {0};
    SxGraph *g = sx_graph_new();
    SxFunc *f = NULL, *J = NULL, *H = NULL;
    if (g) {
      Sx x[6], tau[2];
      sx_sym_vec(g, "x", 6, x);
      chain_sx(g, 2, x, tau);
      f = sx_func_new("c", 1, &(SxVec){"x", 6, x}, 1, &(SxVec){"tau", 2, tau}, &err);
      if (!f) assert_true(err.code == HL_ERR_NOMEM || err.code == HL_ERR_GRAPH);
    }
    if (f) J = sx_func_jacobian(f, 0, 0, &err);
    if (J) H = sx_func_hessian(f, 0, 0, &err);
    if (H) completed = 1;
    hl_alloc_fail_at(0);
    sx_func_free(H);
    sx_func_free(J);
    sx_func_free(f);
    sx_graph_free(g);
  }
  assert_true(completed);
}

/* degenerate shapes: empty inputs and outputs, constant and identity outputs, linear functions */
static void test_sx_degenerate_functions(void **state) {
  (void)state;
  HlError err = {0};
  SxFunc *e = sx_func_new(NULL, 0, NULL, 0, NULL, &err);
  assert_non_null(e);
  double w[16];
  sx_func_eval(e, NULL, NULL, w);
  sx_func_free(e);
  SxGraph *g = sx_graph_new();
  Sx x[3], p = sx_sym(g, "p");
  sx_sym_vec(g, "x", 3, x);
  Sx o[4] = {sx_num(g, 2.0), x[1], sx_mulc(x[0], 3.0), sx_mul(x[2], p)};
  SxVec in[3] = {{"x", 3, x}, {"empty", 0, NULL}, {"p", 1, &p}};
  SxVec out[2] = {{"o", 4, o}, {"none", 0, NULL}};
  SxFunc *f = sx_func_new("deg", 3, in, 2, out, &err);
  assert_non_null(f);
  SxFunc *J = sx_func_jacobian(f, 0, 0, &err), *Jp = sx_func_jacobian(f, 0, 2, &err);
  SxFunc *Je = sx_func_jacobian(f, 1, 0, &err), *Jz = sx_func_jacobian(f, 0, 1, &err);
  SxFunc *H = sx_func_hessian(f, 0, 0, &err), *He = sx_func_hessian(f, 1, 0, &err);
  assert_true(J && Jp && Je && Jz && H && He);
  assert_int_equal(sx_func_out_sparsity(J, 0)->nnz, 3);
  assert_int_equal(sx_func_out_sparsity(Jp, 0)->nnz, 1);
  assert_int_equal(sx_func_out_sparsity(Je, 0)->nnz, 0);
  assert_int_equal(sx_func_out_sparsity(Jz, 0)->nnz, 0);
  assert_int_equal(sx_func_out_sparsity(He, 0)->nnz, 0);
  /* x2 * p is linear in x: no Hessian entry w.r.t. x */
  assert_int_equal(sx_func_out_sparsity(H, 0)->nnz, 0);
  SxFunc *Hp = sx_func_hessian(f, 0, 2, &err);
  assert_non_null(Hp);
  assert_int_equal(sx_func_out_sparsity(Hp, 0)->nnz, 0);
  double xv[3] = {1, 2, 3}, pv = 4, ov[4], jv[3];
  const double *iv[3] = {xv, NULL, &pv};
  double *ovp[2] = {ov, NULL}, *jvp[1] = {jv};
  sx_func_eval(f, iv, ovp, w);
  assert_true(ov[0] == 2 && ov[1] == 2 && ov[2] == 3 && ov[3] == 12);
  sx_func_eval(J, iv, jvp, w);
  assert_true(jv[0] == 3 && jv[1] == 1 && jv[2] == 4); /* CSC: (2,0) (1,1) (3,2) */
  SxFunc *all[] = {f, J, Jp, Je, Jz, H, He, Hp};
  for (size_t k = 0; k < sizeof all / sizeof all[0]; k++) sx_func_free(all[k]);
  assert_null(sx_func_gradient(f = sx_func_new("v", 1, &(SxVec){"x", 3, x}, 1, &(SxVec){"x", 3, x}, &err), 0, 0, &err));
  assert_non_null(strstr(err.msg, "has 3 elements, expected a scalar"));
  sx_func_free(f);
  sx_graph_free(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sx_hash_consing_shares_equal_nodes),
      cmocka_unit_test(test_sx_simplification_rules),
      cmocka_unit_test(test_sx_mixed_graphs_are_a_sticky_error),
      cmocka_unit_test(test_sx_func_new_reports_bad_inputs),
      cmocka_unit_test(test_sx_eval_named_vectors_null_inputs_and_outputs),
      cmocka_unit_test(test_sx_call_inlines_a_function_into_a_bigger_graph),
      cmocka_unit_test(test_sx_substitute_replaces_symbols),
      cmocka_unit_test(test_sx_batch_matches_pointwise_with_strides_and_threads),
      cmocka_unit_test(test_sx_vector_helpers),
      cmocka_unit_test(test_sx_every_allocation_failure_is_clean),
      cmocka_unit_test(test_sx_degenerate_functions),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
