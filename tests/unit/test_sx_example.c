/* test_sx_example.c: the worked example of docs/NUMERIC_CORE.md, kept compiling and checked. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>

#include <cmocka.h>

#include "hypoload/sx.h"

static void test_sx_worked_example(void **state) {
  (void)state;
  /* --- doc example begins --- */
  SxGraph *g = sx_graph_new();
  Sx x[3], p = sx_sym(g, "p");
  sx_sym_vec(g, "x", 3, x); /* x_0, x_1, x_2 */
  Sx c[2] = {
      sx_add(sx_sq(x[0]), sx_mul(p, sx_sin(x[1]))), /* c0 = x0^2 + p sin(x1) */
      sx_add(sx_mul(x[0], x[1]), sx_exp(x[2])),     /* c1 = x0 x1 + exp(x2) */
  };
  SxVec in[2] = {{"x", 3, x}, {"p", 1, &p}};
  HlError err;
  SxFunc *f = sx_func_new("c", 2, in, 1, &(SxVec){"c", 2, c}, &err);
  sx_graph_free(g); /* f owns its tape */

  SxFunc *J = sx_func_jacobian(f, 0, 0, &err); /* d c / d x, 2 x 3 */
  SxFunc *H = sx_func_hessian(f, 0, 0, &err);  /* lower triangle of sum lam_k d2 c_k / dx2 */
  const SxCsc *jp = sx_func_out_sparsity(J, 0), *hp = sx_func_out_sparsity(H, 0);

  double xv[3] = {1.0, 0.5, -1.0}, pv = 2.0, lam[2] = {1.0, 3.0};
  double cv[2], jv[8], hv[8], w[64];
  const double *args[3] = {xv, &pv, lam};
  sx_func_eval(f, args, (double *[]){cv}, w);
  sx_func_eval(J, args, (double *[]){jv}, w);
  sx_func_eval(H, args, (double *[]){hv}, w);
  for (uint32_t j = 0; j < hp->ncol; j++)
    for (uint32_t k = hp->colptr[j]; k < hp->colptr[j + 1]; k++)
      printf("H(%u,%u) = %g\n", hp->row[k], j, hv[k]);
  /* --- doc example ends --- */
  assert_true(sx_func_work(f) <= 64 && sx_func_work(J) <= 64 && sx_func_work(H) <= 64);
  assert_true(fabs(cv[0] - (1 + 2 * sin(0.5))) < 1e-15 && fabs(cv[1] - (0.5 + exp(-1.0))) < 1e-15);
  /* Jacobian [[2 x0, p cos x1, 0], [x1, x0, exp x2]]: 5 structural nonzeros */
  assert_int_equal(jp->nnz, 5);
  assert_true(fabs(jv[sx_csc_find(jp, 0, 0)] - 2.0) < 1e-15);
  assert_true(fabs(jv[sx_csc_find(jp, 0, 1)] - 2 * cos(0.5)) < 1e-15);
  assert_true(sx_csc_find(jp, 0, 2) < 0);
  assert_true(fabs(jv[sx_csc_find(jp, 1, 2)] - exp(-1.0)) < 1e-15);
  /* Hessian of L = lam0 c0 + lam1 c1: [[2 lam0, lam1, 0], [lam1, -lam0 p sin x1, 0], [0, 0, lam1 exp x2]] */
  assert_int_equal(hp->nnz, 4);
  assert_true(fabs(hv[sx_csc_find(hp, 0, 0)] - 2.0) < 1e-15);
  assert_true(fabs(hv[sx_csc_find(hp, 1, 0)] - 3.0) < 1e-15);
  assert_true(fabs(hv[sx_csc_find(hp, 1, 1)] + 2 * sin(0.5)) < 1e-15);
  assert_true(fabs(hv[sx_csc_find(hp, 2, 2)] - 3 * exp(-1.0)) < 1e-15);
  int irow[4], jcol[4];
  sx_csc_triplets(hp, 1, irow, jcol); /* Ipopt triplets, 1-based here (base 0 for C indexing) */
  assert_true(irow[1] == 2 && jcol[1] == 1);
  sx_func_free(H);
  sx_func_free(J);
  sx_func_free(f);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_sx_worked_example)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
