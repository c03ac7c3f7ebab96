/* test_sx_deriv.c: sparse Jacobians and Lagrangian Hessians on random DAGs against dense ones
 * from repeated directional derivatives (patterns exact), and second derivatives of a 3-link
 * spatial pendulum's inverse dynamics against finite differences of its reverse-mode gradient. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/sx.h"
#include "test_sx_chain.h"
#include "test_sx_random.h"

enum { NX = 10, NF = 6, POOL = 4000 };

static void eval(const SxFunc *f, const double *x, const double *lam, double *out) {
  double *w = malloc(sx_func_work(f) * sizeof *w);
  const double *in[2] = {x, lam};
  double *o[1] = {out};
  sx_func_eval(f, in, o, w);
  free(w);
}

static double relerr(double a, double b) { return fabs(a - b) / fmax(1.0, fmax(fabs(a), fabs(b))); }

static long zeros_kept_j, zeros_kept_h, entries_j, entries_h;

/* One random DAG: J and H from the derivative functions against dense references. */
static void check_dag(uint64_t seed, uint32_t nodes, uint32_t window) {
  SxGraph *g = sx_graph_new();
  Rng r = {seed};
  Sx x[NX], f[NF], lam[NF], *pool = malloc(POOL * sizeof *pool);
  sx_sym_vec(g, "x", NX, x);
  sx_sym_vec(g, "lam", NF, lam);
  random_dag(g, &r, NX, x, nodes, window, NF, f, pool, POOL);
  f[0] = sx_mul(x[3], x[3]); /* a simple one for variety */
  HlError err = {0};
  SxFunc *F = sx_func_new("F", 1, &(SxVec){"x", NX, x}, 1, &(SxVec){"f", NF, f}, &err);
  assert_non_null(F);
  SxFunc *J = sx_func_jacobian(F, 0, 0, &err), *H = sx_func_hessian(F, 0, 0, &err);
  assert_non_null(J);
  assert_non_null(H);
  /* dense references: J e_j by forward mode; H e_j by forward over the reverse gradient */
  Sx dense_j[NF * NX], dense_h[NX * NX], gl[NX], e[NX];
  sx_reverse(NF, f, lam, NX, x, gl);
  for (int j = 0; j < NX; j++) {
    for (int k = 0; k < NX; k++) e[k] = sx_num(g, k == j);
    sx_forward(NF, f, NX, x, e, dense_j + j * NF);
    sx_forward(NX, gl, NX, x, e, dense_h + j * NX);
  }
  SxFunc *DJ = sx_func_new("DJ", 1, &(SxVec){"x", NX, x}, 1, &(SxVec){"j", NF * NX, dense_j}, &err);
  SxFunc *DH = sx_func_new("DH", 2, (SxVec[]){{"x", NX, x}, {"lam", NF, lam}}, 1, &(SxVec){"h", NX * NX, dense_h}, &err);
  assert_non_null(DJ);
  assert_non_null(DH);
  /* the graph-level pattern agrees with the function-level one */
  SxCsc *pj = sx_jac_sparsity(NF, f, NX, x, &err);
  const SxCsc *PJ = sx_func_out_sparsity(J, 0), *PH = sx_func_out_sparsity(H, 0);
  assert_int_equal(pj->nnz, PJ->nnz);
  assert_memory_equal(pj->row, PJ->row, PJ->nnz * sizeof *PJ->row);
  sx_csc_free(pj);
  double xv[NX], lv[NF], jv[NF * NX], hv[NX * NX], dj[NF * NX], dh[NX * NX];
  int seen_j[NF * NX] = {0}, seen_h[NX * NX] = {0};
  for (int pt = 0; pt < 3; pt++) {
    for (int k = 0; k < NX; k++) xv[k] = rng_unif(&r, -1.5, 1.5);
    for (int k = 0; k < NF; k++) lv[k] = rng_unif(&r, -2, 2);
    eval(J, xv, lv, jv);
    eval(H, xv, lv, hv);
    eval(DJ, xv, lv, dj);
    eval(DH, xv, lv, dh);
    for (int j = 0; j < NX; j++)
      for (int i = 0; i < NF; i++) {
        long p = sx_csc_find(PJ, (uint32_t)i, (uint32_t)j);
        double d = dj[j * NF + i];
        if (p < 0) {
          assert_true(d == 0.0); /* no missing entry: outside the pattern the derivative is 0 */
        } else {
          assert_true(relerr(jv[p], d) < 1e-12);
          if (d != 0.0) seen_j[j * NF + i] = 1;
        }
      }
    for (int j = 0; j < NX; j++)
      for (int i = 0; i < NX; i++) {
        double d = dh[j * NX + i];
        assert_true(relerr(d, dh[i * NX + j]) < 1e-10); /* symmetric */
        long p = sx_csc_find(PH, (uint32_t)(i > j ? i : j), (uint32_t)(i > j ? j : i));
        if (p < 0) {
          assert_true(d == 0.0);
        } else {
          assert_true(relerr(hv[p], d) < 1e-10);
          if (d != 0.0) seen_h[j * NX + i] = 1;
        }
      }
  }
  for (uint32_t j = 0; j < NX; j++)
    for (uint32_t p = PJ->colptr[j]; p < PJ->colptr[j + 1]; p++) {
      entries_j++;
      zeros_kept_j += !seen_j[j * NF + PJ->row[p]];
    }
  for (uint32_t j = 0; j < NX; j++)
    for (uint32_t p = PH->colptr[j]; p < PH->colptr[j + 1]; p++) {
      entries_h++;
      zeros_kept_h += !seen_h[j * NX + PH->row[p]];
    }
  sx_func_free(F);
  sx_func_free(J);
  sx_func_free(H);
  sx_func_free(DJ);
  sx_func_free(DH);
  free(pool);
  sx_graph_free(g);
}

static void test_sx_random_dags_sparse_equals_dense(void **state) {
  (void)state;
  for (uint64_t s = 1; s <= 40; s++) check_dag(s * 7919, 60 + (uint32_t)(s * 13 % 200), s % 3 ? 4 : 40);
  printf("random DAGs: Jacobian %ld pattern entries, %ld numerically zero at all test points; "
         "Hessian %ld entries, %ld zero\n",
         entries_j, zeros_kept_j, entries_h, zeros_kept_h);
}

/* Colourings: column colouring separates columns sharing a row; star colouring is a valid
 * distance-1 colouring without two-coloured paths on four vertices. */
static void test_sx_colourings_are_valid(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Rng r = {99};
  Sx x[NX], f[NF], pool[400];
  sx_sym_vec(g, "x", NX, x);
  random_dag(g, &r, NX, x, 300, 4, NF, f, pool, 400);
  SxCsc *h = sx_hess_sparsity(NF, f, NX, x, NULL);
  assert_non_null(h);
  extern long sx_colour_star(const SxCsc *s, uint32_t *colour);
  uint32_t col[NX];
  long nc = sx_colour_star(h, col);
  assert_true(nc >= 1);
  int adj[NX][NX] = {{0}};
  for (uint32_t j = 0; j < NX; j++)
    for (uint32_t p = h->colptr[j]; p < h->colptr[j + 1]; p++) adj[h->row[p]][j] = h->row[p] != j;
  for (int a = 0; a < NX; a++)
    for (int b = 0; b < NX; b++) {
      if (!adj[a][b]) continue;
      assert_true(col[a] != col[b]);
      for (int c = 0; c < NX; c++)
        for (int d = 0; d < NX; d++)
          if (adj[b][c] && adj[c][d] && c != a && d != b && d != a)
            assert_false(col[a] == col[c] && col[b] == col[d]); /* a-b-c-d two-coloured */
    }
  sx_csc_free(h);
  sx_graph_free(g);
}

/* ---- 3-link spatial pendulum: recursive Newton-Euler in the world frame with the helpers ---- */
static void pendulum_id(SxGraph *g, const int axis[3], const Sx *x, Sx *tau) {
  const double L = 0.4, m = 3.0, I = m * L * L / 12;
  SxM33 R = sx_m33_identity(g);
  SxV3 w = sx_v3_zero(g), al = sx_v3_zero(g), ap = sx_v3_zero(g), p = sx_v3_zero(g);
  SxV3 k[3], pj[4], ac[3], ww[3], aa[3], cc[3];
  SxM33 Rs[3];
  for (int i = 0; i < 3; i++) {
    SxM33 Rj = axis[i] == 0 ? sx_m33_rotx(x[i]) : axis[i] == 1 ? sx_m33_roty(x[i]) : sx_m33_rotz(x[i]);
    R = sx_m33_mul(R, Rj);
    double e[3] = {axis[i] == 0, axis[i] == 1, axis[i] == 2};
    k[i] = sx_m33_mulv(R, sx_v3_num(g, e[0], e[1], e[2]));
    SxV3 wj = sx_v3_scale(x[3 + i], k[i]);
    al = sx_v3_add(al, sx_v3_add(sx_v3_scale(x[6 + i], k[i]), sx_v3_cross(w, wj)));
    w = sx_v3_add(w, wj);
    SxV3 d = sx_m33_mulv(R, sx_v3_num(g, L, 0, 0)), dh = sx_v3_scalec(0.5, d);
    pj[i] = p;
    cc[i] = sx_v3_add(p, dh);
    ac[i] = sx_v3_add(ap, sx_v3_add(sx_v3_cross(al, dh), sx_v3_cross(w, sx_v3_cross(w, dh))));
    ap = sx_v3_add(ap, sx_v3_add(sx_v3_cross(al, d), sx_v3_cross(w, sx_v3_cross(w, d))));
    p = sx_v3_add(p, d);
    ww[i] = w;
    aa[i] = al;
    Rs[i] = R;
  }
  pj[3] = p;
  SxV3 F = sx_v3_zero(g), N = sx_v3_zero(g), grav = sx_v3_num(g, 0, -CHAIN_G, 0);
  const double Ib[9] = {1e-3, 0, 0, 0, I, 0, 0, 0, I}; /* rod along body x */
  for (int i = 2; i >= 0; i--) {
    SxM33 Iw = sx_m33_mul(sx_m33_mul(Rs[i], sx_m33_num(g, Ib)), sx_m33_transpose(Rs[i]));
    SxV3 fi = sx_v3_scalec(m, sx_v3_sub(ac[i], grav));
    SxV3 ni = sx_v3_add(sx_m33_mulv(Iw, aa[i]), sx_v3_cross(ww[i], sx_m33_mulv(Iw, ww[i])));
    N = sx_v3_add(sx_v3_add(N, ni), sx_v3_add(sx_v3_cross(sx_v3_sub(cc[i], pj[i]), fi),
                                              sx_v3_cross(sx_v3_sub(pj[i + 1], pj[i]), F)));
    F = sx_v3_add(F, fi);
    tau[i] = sx_v3_dot(k[i], N);
  }
}

static void test_sx_pendulum_planar_case_matches_the_chain(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[9], tau[3];
  sx_sym_vec(g, "x", 9, x);
  const int zzz[3] = {2, 2, 2};
  pendulum_id(g, zzz, x, tau);
  SxFunc *f = sx_func_new("pend", 1, &(SxVec){"x", 9, x}, 1, &(SxVec){"tau", 3, tau}, NULL);
  double xv[9], t[3], th[3];
  chain_point(3, xv);
  eval(f, xv, NULL, t);
  chain_hand(3, xv, th);
  for (int i = 0; i < 3; i++) assert_true(relerr(t[i], th[i]) < 1e-12);
  sx_func_free(f);
  sx_graph_free(g);
}

static void test_sx_pendulum_hessian_against_fd_of_gradient(void **state) {
  (void)state;
  SxGraph *g = sx_graph_new();
  Sx x[9], tau[3], lam[3];
  sx_sym_vec(g, "x", 9, x);
  sx_sym_vec(g, "lam", 3, lam);
  const int axes[3] = {2, 0, 1};
  pendulum_id(g, axes, x, tau);
  HlError err = {0};
  SxFunc *f = sx_func_new("pend", 1, &(SxVec){"x", 9, x}, 1, &(SxVec){"tau", 3, tau}, &err);
  Sx L = sx_dot(g, 3, lam, tau);
  SxFunc *fl = sx_func_new("lag", 2, (SxVec[]){{"x", 9, x}, {"lam", 3, lam}}, 1, &(SxVec){"L", 1, &L}, &err);
  SxFunc *gr = sx_func_gradient(fl, 0, 0, &err), *H = sx_func_hessian(f, 0, 0, &err), *J = sx_func_jacobian(f, 0, 0, &err);
  assert_non_null(gr);
  assert_non_null(H);
  assert_non_null(J);
  const SxCsc *ph = sx_func_out_sparsity(H, 0), *pjac = sx_func_out_sparsity(J, 0);
  double xv[9], lv[3] = {0.7, -1.3, 2.1}, hv[64], jv[32], worst = 0;
  for (int i = 0; i < 9; i++) xv[i] = 0.5 * sin(2.3 * i + 0.4);
  eval(H, xv, lv, hv);
  eval(J, xv, lv, jv);
  for (int j = 0; j < 9; j++) {
    double h = 1e-4, xp[9], xm[9], gp[9], gm[9], fp[3], fm[3];
    memcpy(xp, xv, sizeof xp);
    memcpy(xm, xv, sizeof xm);
    xp[j] += h;
    xm[j] -= h;
    eval(gr, xp, lv, gp);
    eval(gr, xm, lv, gm);
    eval(f, xp, lv, fp);
    eval(f, xm, lv, fm);
    for (int i = 0; i < 9; i++) {
      double fd = (gp[i] - gm[i]) / (2 * h);
      long p = sx_csc_find(ph, (uint32_t)(i > j ? i : j), (uint32_t)(i > j ? j : i));
      double got = p < 0 ? 0 : hv[p];
      double e = fabs(got - fd) / fmax(1.0, fabs(fd));
      if (e > worst) worst = e;
      assert_true(e < 1e-6);
    }
    for (int i = 0; i < 3; i++) {
      double fd = (fp[i] - fm[i]) / (2 * h);
      long p = sx_csc_find(pjac, (uint32_t)i, (uint32_t)j);
      assert_true(relerr(p < 0 ? 0 : jv[p], fd) < 1e-6);
    }
  }
  printf("3-link pendulum: Hessian (%u lower entries) vs FD of reverse gradient, worst %.2e\n", ph->nnz, worst);
  sx_func_free(f);
  sx_func_free(fl);
  sx_func_free(gr);
  sx_func_free(H);
  sx_func_free(J);
  sx_graph_free(g);
}

/* the derivative of a derivative function: the Hessian equals the Jacobian of the gradient */
static void test_sx_derivative_functions_differentiate_again(void **state) {
  (void)state;
  HlError err = {0};
  SxFunc *f = chain_func(4, &err);
  SxGraph *g = sx_graph_new();
  Sx x[12], t[4], lam[4];
  sx_sym_vec(g, "x", 12, x);
  sx_sym_vec(g, "lam", 4, lam);
  const Sx *in[1] = {x};
  Sx *out[1] = {t};
  sx_func_call(f, g, in, out);
  Sx L = sx_dot(g, 4, lam, t);
  SxFunc *fl = sx_func_new("L", 2, (SxVec[]){{"x", 12, x}, {"lam", 4, lam}}, 1, &(SxVec){"L", 1, &L}, &err);
  SxFunc *gr = sx_func_gradient(fl, 0, 0, &err), *jg = sx_func_jacobian(gr, 0, 0, &err), *H = sx_func_hessian(f, 0, 0, &err);
  assert_non_null(jg);
  const SxCsc *pj = sx_func_out_sparsity(jg, 0), *ph = sx_func_out_sparsity(H, 0);
  double xv[12], lv[4] = {1, 2, 3, 4}, jv[200], hv[200];
  chain_point(4, xv);
  eval(jg, xv, lv, jv);
  eval(H, xv, lv, hv);
  for (uint32_t j = 0; j < 12; j++)
    for (uint32_t p = pj->colptr[j]; p < pj->colptr[j + 1]; p++) {
      uint32_t i = pj->row[p];
      long q = sx_csc_find(ph, i > j ? i : j, i > j ? j : i);
      assert_true(q >= 0);
      assert_true(relerr(jv[p], hv[q]) < 1e-12);
    }
  sx_func_free(f);
  sx_func_free(fl);
  sx_func_free(gr);
  sx_func_free(jg);
  sx_func_free(H);
  sx_graph_free(g);
}

/* more than 64 inputs: the bitset sweeps take several blocks; check columns of the second one */
static void test_sx_patterns_across_bitset_blocks(void **state) {
  (void)state;
  enum { N = 30, NXC = 3 * N };
  HlError err = {0};
  SxFunc *f = chain_func(N, &err), *J = sx_func_jacobian(f, 0, 0, &err), *H = sx_func_hessian(f, 0, 0, &err);
  assert_non_null(J);
  assert_non_null(H);
  const SxCsc *pj = sx_func_out_sparsity(J, 0), *ph = sx_func_out_sparsity(H, 0);
  assert_int_equal(pj->nnz, N * NXC); /* every torque depends on every q, qd, qdd */
  /* lam . tau is linear in qdd and in no product qd x qdd: those blocks are structurally zero */
  for (uint32_t j = N; j < NXC; j++)
    for (uint32_t p = ph->colptr[j]; p < ph->colptr[j + 1]; p++) assert_true(j < 2 * N && ph->row[p] < 2 * N);
  double x[NXC], lam[N], *jv = malloc(pj->nnz * sizeof *jv), *hv = malloc((ph->nnz + 1) * sizeof *hv);
  chain_point(N, x);
  for (int i = 0; i < N; i++) lam[i] = 1.0 + 0.1 * i;
  eval(J, x, lam, jv);
  eval(H, x, lam, hv);
  SxGraph *g = sx_graph_new();
  Sx xs[NXC], tau[N], ls[N], gl[NXC];
  sx_sym_vec(g, "x", NXC, xs);
  sx_sym_vec(g, "lam", N, ls);
  chain_sx(g, N, xs, tau);
  sx_reverse(N, tau, ls, NXC, xs, gl);
  SxFunc *gr = sx_func_new("g", 2, (SxVec[]){{"x", NXC, xs}, {"lam", N, ls}}, 1, &(SxVec){"g", NXC, gl}, &err);
  const uint32_t cols[3] = {70, 75, 89}; /* qd and qdd columns in the second 64-block */
  for (int c = 0; c < 3; c++) {
    uint32_t j = cols[c];
    double h = 1e-5, xp[NXC], xm[NXC], tp[N], tm[N], gp[NXC], gm[NXC];
    memcpy(xp, x, sizeof xp);
    memcpy(xm, x, sizeof xm);
    xp[j] += h;
    xm[j] -= h;
    eval(f, xp, lam, tp);
    eval(f, xm, lam, tm);
    eval(gr, xp, lam, gp);
    eval(gr, xm, lam, gm);
    for (uint32_t i = 0; i < N; i++)
      assert_true(relerr(jv[sx_csc_find(pj, i, j)], (tp[i] - tm[i]) / (2 * h)) < 1e-6);
    for (uint32_t i = 0; i < NXC; i++) {
      long p = sx_csc_find(ph, i > j ? i : j, i > j ? j : i);
      assert_true(relerr(p < 0 ? 0 : hv[p], (gp[i] - gm[i]) / (2 * h)) < 1e-6);
    }
  }
  free(jv);
  free(hv);
  sx_func_free(gr);
  sx_func_free(f);
  sx_func_free(J);
  sx_func_free(H);
  sx_graph_free(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sx_random_dags_sparse_equals_dense),
      cmocka_unit_test(test_sx_colourings_are_valid),
      cmocka_unit_test(test_sx_pendulum_planar_case_matches_the_chain),
      cmocka_unit_test(test_sx_pendulum_hessian_against_fd_of_gradient),
      cmocka_unit_test(test_sx_derivative_functions_differentiate_again),
      cmocka_unit_test(test_sx_patterns_across_bitset_blocks),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
