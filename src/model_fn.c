/* model_fn.c: OpenSim functions (osim.h) on expression-graph scalars, with f' and f''.
 *
 * Piecewise functions select their piece with a chain of if_else nodes built from the right:
 * res = right extrapolation; for k = n-2 .. 0: res = (x <= x_k+1) ? piece_k : res; finally
 * res = (x < x_0) ? left extrapolation : res. This is the interval choice of
 * osim_function_eval (at a knot both neighbouring pieces agree in value and slope), so the
 * graph reproduces the double evaluation and its derivatives branch by branch. */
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
