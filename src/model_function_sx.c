/* model_function_sx.c: OpenSim functions (osim.h) on expression-graph scalars, with f' and f''.
 *
 * Piecewise functions select their piece with a chain of if_else nodes built from the right:
 * res = right extrapolation; for k = n-2 .. 0: res = (x <= x_k+1) ? piece_k : res; finally
 * res = (x < x_0) ? left extrapolation : res. This is the interval choice of
 * osim_function_eval (at a knot both neighbouring pieces agree in value and slope), so the
 * graph reproduces the double evaluation and its derivatives branch by branch.
 *
 * Knot smoothing (model_fn_smooth, eps > 0). A cubic spline is C2 but its third derivative
 * jumps at every knot, and the linear extrapolation outside the knots joins it C1 only. An
 * inverse dynamics that uses f'' (transform accelerations f' qdd + f'' qd^2) therefore has a
 * kink in q at every knot, and an NLP solver cycles when the optimum sits on one. With pieces
 * P_-1 (left line), P_0 .. P_n-2, P_n-1 (right line) and D_j = P_j - P_j-1 (a polynomial in
 * u_j = x - x_j, zero with its slope at u_j = 0), the spline is
 *   S(x) = P_-1(x) + sum_j D_j(x) H(u_j)          (H the unit step),
 * and the smoothed function replaces H by the logistic s(u/eps) = (1 + tanh(u / 2 eps)) / 2:
 *   S_eps(x) = S(x) + sum_j D_j(x) (s(u_j/eps) - H(u_j)),
 * which is C-infinity. It is built as the exact if_else chain plus one term per knot, with
 * H(u_j) from one comparison per knot (at u_j = 0 the exact chain's choice of piece); each term
 * is below |D_j| e^-|u_j|/eps, so away from its knot it adds zero (exactly, once tanh rounds to
 * +-1). Bounds of the change: model.h. Piecewise-constant functions are left exact (their steps
 * are not meant to be smoothed). */
#include <math.h>

#include "hypoload/model.h"

static void piecewise(const OsimFunction *f, Sx x, Sx *v, Sx *d1, Sx *d2) {
  int n = f->n;
  SxGraph *g = x.g;
  (void)g;
  Sx rv = {0}, r1 = {0}, r2 = {0};
  if (f->kind == OSIM_FN_PIECEWISE_CONSTANT) {
    rv = sx_c(x, f->y[n - 1]);
    for (int k = n - 2; k >= 0; k--) rv = sx_if_else(sx_lt(x, sx_c(x, f->x[k + 1])), sx_c(x, f->y[k]), rv);
    if (v) *v = rv;
    if (d1) *d1 = sx_c(x, 0.0);
    if (d2) *d2 = sx_c(x, 0.0);
    return;
  }
  bool cubic = f->kind != OSIM_FN_PIECEWISE_LINEAR;
  /* right extrapolation */
  Sx dxr = sx_addc(x, -f->x[n - 1]);
  if (v) rv = sx_addc(sx_mulc(dxr, f->b[n - 1]), f->y[n - 1]);
  if (d1) r1 = sx_c(x, f->b[n - 1]);
  if (d2) r2 = sx_c(x, 0.0);
  for (int k = n - 2; k >= 0; k--) {
    Sx in = sx_le(x, sx_c(x, f->x[k + 1]));
    Sx dx = sx_addc(x, -f->x[k]);
    double b = f->b[k], c = cubic ? f->c[k] : 0.0, d = cubic ? f->d[k] : 0.0;
    if (v) {
      Sx p = sx_addc(sx_mul(dx, sx_addc(sx_mul(dx, sx_addc(sx_mulc(dx, d), c)), b)), f->y[k]);
      rv = sx_if_else(in, p, rv);
    }
    if (d1) {
      Sx p = sx_addc(sx_mul(dx, sx_addc(sx_mulc(dx, 3.0 * d), 2.0 * c)), b);
      r1 = sx_if_else(in, p, r1);
    }
    if (d2) {
      Sx p = sx_addc(sx_mulc(dx, 6.0 * d), 2.0 * c);
      r2 = sx_if_else(in, p, r2);
    }
  }
  Sx left = sx_lt(x, sx_c(x, f->x[0]));
  if (v) *v = sx_if_else(left, sx_addc(sx_mulc(sx_addc(x, -f->x[0]), f->b[0]), f->y[0]), rv);
  if (d1) *d1 = sx_if_else(left, sx_c(x, f->b[0]), r1);
  if (d2) *d2 = sx_if_else(left, sx_c(x, 0.0), r2);
}

#define KNOT_GAP 1e-6 /* pieces narrower than this are merged with their knots (osim_function.c floors
                        the spline algebra's spacings at 1e-7) */

/* Taylor coefficients at x_j of piece j (j = -1 .. n-1: lines outside, cubics inside). */
static void piece_at(const OsimFunction *f, int j, double xj, double p[4]) {
  int n = f->n;
  if (j < 0 || j >= n - 1) { /* extrapolation line through the end knot */
    int e = j < 0 ? 0 : n - 1;
    p[1] = f->b[e];
    p[0] = f->y[e] + (xj - f->x[e]) * p[1];
    p[2] = p[3] = 0.0;
    return;
  }
  double h = xj - f->x[j], b = f->b[j], c = f->c[j], d = f->d[j];
  p[0] = f->y[j] + h * (b + h * (c + h * d));
  p[1] = b + h * (2.0 * c + 3.0 * h * d);
  p[2] = c + 3.0 * h * d;
  p[3] = d;
}

/* Add knot j's correction D_j (s(u/eps) - H(u)) to v, d1, d2, with H(0) as the exact chain
 * decides at the knot itself (the piece on its left, except at x_0). */
static void knot_correction(const OsimFunction *f, int j, double eps, Sx x, Sx *v, Sx *d1, Sx *d2) {
  double xj = f->x[j], a[4], b[4], D[4];
  /* a piece narrower than the fit's knot floor (repeated knots) is never used on its own: its
   * knots act as one, from the last wide piece on the left to the next one on the right */
  if (j < f->n - 1 && !(f->x[j + 1] - xj > KNOT_GAP)) return;
  int left = j - 1;
  while (left >= 0 && !(f->x[left + 1] - f->x[left] > KNOT_GAP)) left--;
  piece_at(f, left, xj, a);
  piece_at(f, j, xj, b);
  for (int i = 0; i < 4; i++) D[i] = b[i] - a[i];
  D[0] = 0.0; /* continuity of the value (a rounding residue otherwise) */
  if (D[1] == 0.0 && D[2] == 0.0 && D[3] == 0.0) return;
  Sx u = sx_addc(x, -xj);
  Sx Dv = sx_mul(u, sx_addc(sx_mul(u, sx_addc(sx_mulc(u, D[3]), D[2])), D[1]));
  Sx D1 = sx_addc(sx_mul(u, sx_addc(sx_mulc(u, 3.0 * D[3]), 2.0 * D[2])), D[1]);
  Sx D2 = sx_addc(sx_mulc(u, 6.0 * D[3]), 2.0 * D[2]);
  /* w = s(u/eps) - H(u), t = tanh(u / 2 eps): s = (1 + t)/2, s' = (1 - t^2)/(4 eps),
   * s'' = -t (1 - t^2)/(4 eps^2); w is below e^-|u|/eps, so far knots add (exact) zeros */
  Sx t = sx_tanh(sx_mulc(u, 0.5 / eps));
  /* 1/2 - H(u); the exact chain gives x_0 itself to piece 0 (x < x_0 is the left line) */
  Sx right = j == 0 ? sx_ge(u, sx_c(x, 0.0)) : sx_gt(u, sx_c(x, 0.0));
  Sx half = sx_if_else(right, sx_c(x, -0.5), sx_c(x, 0.5));
  Sx w = sx_add(sx_mulc(t, 0.5), half);
  Sx omt2 = sx_csub(1.0, sx_sq(t));
  Sx w1 = sx_mulc(omt2, 0.25 / eps);
  Sx w2 = sx_mulc(sx_mul(t, omt2), -0.25 / (eps * eps));
  if (v) *v = sx_add(*v, sx_mul(Dv, w));
  if (d1) *d1 = sx_add(*d1, sx_add(sx_mul(D1, w), sx_mul(Dv, w1)));
  if (d2)
    *d2 = sx_add(*d2, sx_add(sx_add(sx_mul(D2, w), sx_mulc(sx_mul(D1, w1), 2.0)), sx_mul(Dv, w2)));
}

/* The exact if_else chain plus one correction per knot. */
static void piecewise_smooth(const OsimFunction *f, double eps, Sx x, Sx *v, Sx *d1, Sx *d2) {
  Sx ev = {0}, e1 = {0}, e2 = {0};
  piecewise(f, x, &ev, &e1, &e2);
  for (int j = 0; j < f->n; j++) knot_correction(f, j, eps, x, &ev, &e1, &e2);
  if (v) *v = ev;
  if (d1) *d1 = e1;
  if (d2) *d2 = e2;
}

void model_fn_smooth(const OsimFunction *f, double eps, Sx x, Sx *v, Sx *d1, Sx *d2) {
  if (!(eps > 0.0)) {
    model_fn(f, x, v, d1, d2);
    return;
  }
  switch (f->kind) {
  case OSIM_FN_SIMM_SPLINE:
  case OSIM_FN_NATURAL_SPLINE:
  case OSIM_FN_PIECEWISE_LINEAR:
    if (f->n >= 2) {
      piecewise_smooth(f, eps, x, v, d1, d2);
      return;
    }
    break;
  case OSIM_FN_MULTIPLIER: {
    Sx iv = {0}, i1 = {0}, i2 = {0};
    model_fn_smooth(f->inner, eps, x, v ? &iv : NULL, d1 ? &i1 : NULL, d2 ? &i2 : NULL);
    if (v) *v = sx_mulc(iv, f->scale);
    if (d1) *d1 = sx_mulc(i1, f->scale);
    if (d2) *d2 = sx_mulc(i2, f->scale);
    return;
  }
  default: break;
  }
  model_fn(f, x, v, d1, d2);
}

void model_fn(const OsimFunction *f, Sx x, Sx *v, Sx *d1, Sx *d2) {
  switch (f->kind) {
  case OSIM_FN_CONSTANT:
    if (v) *v = sx_c(x, f->value);
    if (d1) *d1 = sx_c(x, 0.0);
    if (d2) *d2 = sx_c(x, 0.0);
    return;
  case OSIM_FN_LINEAR:
    if (v) *v = sx_addc(sx_mulc(x, f->coef[0]), f->coef[1]);
    if (d1) *d1 = sx_c(x, f->coef[0]);
    if (d2) *d2 = sx_c(x, 0.0);
    return;
  case OSIM_FN_POLYNOMIAL: {
    /* Horner with derivatives: h <- h x + 2 g, g <- g x + p, p <- p x + c */
    Sx p = sx_c(x, 0.0), gd = sx_c(x, 0.0), h = sx_c(x, 0.0);
    for (int i = 0; i < f->n; i++) {
      if (d2) h = sx_add(sx_mul(h, x), sx_mulc(gd, 2.0));
      gd = sx_add(sx_mul(gd, x), p);
      p = sx_addc(sx_mul(p, x), f->coef[i]);
    }
    if (v) *v = p;
    if (d1) *d1 = gd;
    if (d2) *d2 = h;
    return;
  }
  case OSIM_FN_SIMM_SPLINE:
  case OSIM_FN_NATURAL_SPLINE:
  case OSIM_FN_PIECEWISE_LINEAR:
  case OSIM_FN_PIECEWISE_CONSTANT: piecewise(f, x, v, d1, d2); return;
  case OSIM_FN_MULTIPLIER: {
    Sx iv = {0}, i1 = {0}, i2 = {0};
    model_fn(f->inner, x, v ? &iv : NULL, d1 ? &i1 : NULL, d2 ? &i2 : NULL);
    if (v) *v = sx_mulc(iv, f->scale);
    if (d1) *d1 = sx_mulc(i1, f->scale);
    if (d2) *d2 = sx_mulc(i2, f->scale);
    return;
  }
  }
}
