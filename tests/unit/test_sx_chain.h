/* test_sx_chain.h: the planar n-link chain inverse dynamics of ../shared/bench/CHAIN.md, built on
 * expression-graph scalars and hand-written on doubles (shared by the tests and the benchmark). */
#ifndef TEST_SX_CHAIN_H
#define TEST_SX_CHAIN_H

#include <math.h>

#include "hypoload/sx.h"

#define CHAIN_L 0.4
#define CHAIN_M 3.0
#define CHAIN_G 9.81
#define CHAIN_MAXN 64

/* tau[0..n-1] from x = [q, qd, qdd] (3n symbols) */
static inline void chain_sx(SxGraph *g, int n, const Sx *x, Sx *tau) {
  const double L = CHAIN_L, m = CHAIN_M, I = m * L * L / 12;
  Sx a = sx_num(g, 0), w = a, al = a, jx = a, jy = a;
  Sx cx[CHAIN_MAXN], cy[CHAIN_MAXN], th[CHAIN_MAXN], aa[CHAIN_MAXN];
  for (int i = 0; i < n; i++) {
    a = sx_add(a, x[i]);
    w = sx_add(w, x[n + i]);
    al = sx_add(al, x[2 * n + i]);
    Sx c = sx_cos(a), s = sx_sin(a), w2 = sx_sq(w);
    cx[i] = sx_sub(sx_sub(jx, sx_mul(sx_mulc(s, L / 2), al)), sx_mul(sx_mulc(c, L / 2), w2));
    cy[i] = sx_sub(sx_add(jy, sx_mul(sx_mulc(c, L / 2), al)), sx_mul(sx_mulc(s, L / 2), w2));
    jx = sx_add(jx, sx_sub(sx_neg(sx_mul(sx_mulc(s, L), al)), sx_mul(sx_mulc(c, L), w2)));
    jy = sx_add(jy, sx_sub(sx_mul(sx_mulc(c, L), al), sx_mul(sx_mulc(s, L), w2)));
    th[i] = a;
    aa[i] = al;
  }
  Sx fx = sx_num(g, 0), fy = fx, M = fx;
  for (int i = n - 1; i >= 0; i--) {
    Sx c = sx_cos(th[i]), s = sx_sin(th[i]);
    Sx cyg = sx_addc(cy[i], CHAIN_G);
    Sx t = sx_mulc(aa[i], I);
    t = sx_add(t, sx_mul(sx_mulc(c, L / 2 * m), cyg));
    t = sx_sub(t, sx_mul(sx_mulc(s, L / 2 * m), cx[i]));
    t = sx_add(t, sx_mul(sx_mulc(c, L), fy));
    t = sx_sub(t, sx_mul(sx_mulc(s, L), fx));
    M = sx_add(M, t);
    tau[i] = M;
    fx = sx_add(fx, sx_mulc(cx[i], m));
    fy = sx_add(fy, sx_mulc(cyg, m));
  }
}

/* The same arithmetic on doubles with stack arrays (the benchmark's floor). */
static inline void chain_hand(int n, const double *x, double *tau) {
  const double L = CHAIN_L, m = CHAIN_M, I = m * L * L / 12, g = CHAIN_G;
  double a = 0, w = 0, al = 0, jx = 0, jy = 0;
  double cx[CHAIN_MAXN], cy[CHAIN_MAXN], th[CHAIN_MAXN], aa[CHAIN_MAXN];
  for (int i = 0; i < n; i++) {
    a += x[i];
    w += x[n + i];
    al += x[2 * n + i];
    double c = cos(a), s = sin(a), w2 = w * w;
    cx[i] = jx - (L / 2) * s * al - (L / 2) * c * w2;
    cy[i] = jy + (L / 2) * c * al - (L / 2) * s * w2;
    jx += -L * s * al - L * c * w2;
    jy += L * c * al - L * s * w2;
    th[i] = a;
    aa[i] = al;
  }
  double fx = 0, fy = 0, M = 0;
  for (int i = n - 1; i >= 0; i--) {
    double c = cos(th[i]), s = sin(th[i]);
    M += I * aa[i] + ((L / 2) * c) * m * (cy[i] + g) - ((L / 2) * s) * m * cx[i] + (L * c) * fy - (L * s) * fx;
    tau[i] = M;
    fx += m * cx[i];
    fy += m * (cy[i] + g);
  }
}

static inline void chain_point(int n, double *x) {
  for (int i = 0; i < 3 * n; i++) x[i] = 0.1 * sin(1.7 * i + 0.3);
}

/* SxFunc "chain" with input x (3n) and output tau (n) */
static inline SxFunc *chain_func(int n, HlError *err) {
  SxGraph *g = sx_graph_new();
  Sx x[3 * CHAIN_MAXN], tau[CHAIN_MAXN];
  sx_sym_vec(g, "x", (uint32_t)(3 * n), x);
  chain_sx(g, n, x, tau);
  SxFunc *f = sx_func_new("chain", 1, &(SxVec){"x", (uint32_t)(3 * n), x}, 1, &(SxVec){"tau", (uint32_t)n, tau}, err);
  sx_graph_free(g);
  return f;
}

#endif
