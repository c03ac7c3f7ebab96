/* osim_function.c: OpenSim functions of one variable (Constant, Linear, Polynomial, SimmSpline,
 * NaturalCubicSpline, PiecewiseLinear, PiecewiseConstant, Multiplier) in double precision.
 *
 * SimmSpline is the cubic spline of Forsythe, Malcolm & Moler, "Computer Methods for
 * Mathematical Computations" (1977), routine SPLINE: interior continuity of f' and f'', end
 * conditions matching the third derivative of the cubic through the first (last) four knots
 * (third divided differences); with three knots those end terms are zero, with two the spline
 * is the line through them. Outside [x_0, x_n-1] OpenSim extrapolates linearly with the end
 * slope (f'' = 0 there). Knot spacings are floored at 1e-7 as OpenSim floors them, so
 * repeated knots give a steep but finite spline instead of a division by zero. */
#include <math.h>

#include "hypoload/osim.h"

#define KNOT_GAP_MIN 1e-7 /* smallest knot spacing used in the spline algebra (m or rad) */

static double gap(double a, double b) {
  double h = b - a;
  return h > KNOT_GAP_MIN ? h : KNOT_GAP_MIN;
}

/* FMM spline coefficients for knots x, y (n >= 2) into b, c, d (each size n). */
static void fit_fmm(int n, const double *x, const double *y, double *b, double *c, double *d) {
  if (n == 2) {
    b[0] = b[1] = (y[1] - y[0]) / gap(x[0], x[1]);
    c[0] = c[1] = d[0] = d[1] = 0.0;
    return;
  }
  int nm1 = n - 1, nm2 = n - 2;
  /* tridiagonal system: b diagonal, d off-diagonal, c right-hand side */
  d[0] = gap(x[0], x[1]);
  c[1] = (y[1] - y[0]) / d[0];
  for (int i = 1; i < nm1; i++) {
    d[i] = gap(x[i], x[i + 1]);
    b[i] = 2.0 * (d[i - 1] + d[i]);
    c[i + 1] = (y[i + 1] - y[i]) / d[i];
    c[i] = c[i + 1] - c[i];
  }
  b[0] = -d[0];
  b[nm1] = -d[nm2];
  c[0] = c[nm1] = 0.0;
  if (n > 3) { /* third derivatives at the ends from divided differences */
    c[0] = c[2] / gap(x[1], x[3]) - c[1] / gap(x[0], x[2]);
    c[nm1] = c[nm2] / gap(x[n - 3], x[nm1]) - c[n - 3] / gap(x[n - 4], x[nm2]);
    c[0] = c[0] * d[0] * d[0] / gap(x[0], x[3]);
    c[nm1] = -c[nm1] * d[nm2] * d[nm2] / gap(x[n - 4], x[nm1]);
  }
  for (int i = 1; i < n; i++) { /* forward elimination */
    double t = d[i - 1] / b[i - 1];
    b[i] -= t * d[i - 1];
    c[i] -= t * c[i - 1];
  }
  c[nm1] /= b[nm1]; /* back substitution */
  for (int i = nm2; i >= 0; i--) c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
  b[nm1] = (y[nm1] - y[nm2]) / d[nm2] + d[nm2] * (c[nm2] + 2.0 * c[nm1]);
  for (int i = 0; i < nm1; i++) {
    b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
    d[i] = (c[i + 1] - c[i]) / d[i];
    c[i] *= 3.0;
  }
  c[nm1] *= 3.0;
  d[nm1] = d[nm2];
}

/* Natural cubic spline (f'' = 0 at both ends): solve for the second derivatives M_i with the
 * Thomas algorithm, then write the same per-interval cubic form as the FMM spline. */
static void fit_natural(int n, const double *x, const double *y, double *b, double *c,
                        double *d) {
  if (n == 2) {
    fit_fmm(n, x, y, b, c, d);
    return;
  }
  /* c holds M (second derivatives) first; d and b are scratch for the elimination */
  c[0] = c[n - 1] = 0.0;
  /* interior equations: h_{i-1} M_{i-1} + 2(h_{i-1}+h_i) M_i + h_i M_{i+1} = 6 (s_i - s_{i-1}) */
  double *diag = b, *rhs = d;
  for (int i = 1; i < n - 1; i++) {
    double h0 = gap(x[i - 1], x[i]), h1 = gap(x[i], x[i + 1]);
    diag[i] = 2.0 * (h0 + h1);
    rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
  }
  for (int i = 2; i < n - 1; i++) {
    double h0 = gap(x[i - 1], x[i]);
    double t = h0 / diag[i - 1];
    diag[i] -= t * h0;
    rhs[i] -= t * rhs[i - 1];
  }
  for (int i = n - 2; i >= 1; i--) {
    double h1 = gap(x[i], x[i + 1]);
    c[i] = (rhs[i] - (i < n - 2 ? h1 * c[i + 1] : 0.0)) / diag[i];
  }
  for (int i = 0; i < n - 1; i++) {
    double h = gap(x[i], x[i + 1]);
    b[i] = (y[i + 1] - y[i]) / h - h * (2.0 * c[i] + c[i + 1]) / 6.0;
    d[i] = (c[i + 1] - c[i]) / (6.0 * h);
  }
  {
    double h = gap(x[n - 2], x[n - 1]);
    b[n - 1] = b[n - 2] + h * (c[n - 2] + c[n - 1]) / 2.0; /* f'(x_n-1) */
    d[n - 1] = 0.0;
  }
  for (int i = 0; i < n; i++) c[i] *= 0.5; /* M/2: the dx^2 coefficient */
}

int osim_function_fit(OsimFunction *f, Arena *a) {
  if (f->n < 1 || !f->x || !f->y) return HL_ERR_INPUT;
  int n = f->n;
  if (f->kind == OSIM_FN_PIECEWISE_CONSTANT) return HL_OK;
  if (n < 2) return HL_ERR_INPUT;
  f->b = arena_calloc(a, (size_t)n, sizeof(double));
  f->c = arena_calloc(a, (size_t)n, sizeof(double));
  f->d = arena_calloc(a, (size_t)n, sizeof(double));
  if (!f->b || !f->c || !f->d) return HL_ERR_NOMEM;
  switch (f->kind) {
  case OSIM_FN_SIMM_SPLINE: fit_fmm(n, f->x, f->y, f->b, f->c, f->d); break;
  case OSIM_FN_NATURAL_SPLINE: fit_natural(n, f->x, f->y, f->b, f->c, f->d); break;
  case OSIM_FN_PIECEWISE_LINEAR:
    for (int i = 0; i < n - 1; i++) f->b[i] = (f->y[i + 1] - f->y[i]) / gap(f->x[i], f->x[i + 1]);
    f->b[n - 1] = f->b[n - 2];
    break;
  default: return HL_ERR_INPUT;
  }
  return HL_OK;
}

/* Interval k with x_k <= x <= x_k+1 (x inside the knots). */
static int interval(const double *xs, int n, double x) {
  int lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (x < xs[mid]) hi = mid;
    else lo = mid;
  }
  return lo;
}

double osim_function_eval(const OsimFunction *f, double x, double *d1, double *d2) {
  double v = 0.0, g = 0.0, h = 0.0;
  switch (f->kind) {
  case OSIM_FN_CONSTANT: v = f->value; break;
  case OSIM_FN_LINEAR: v = f->coef[0] * x + f->coef[1]; g = f->coef[0]; break;
  case OSIM_FN_POLYNOMIAL: /* Horner, carrying the first two derivatives */
    for (int i = 0; i < f->n; i++) {
      h = h * x + 2.0 * g;
      g = g * x + v;
      v = v * x + f->coef[i];
    }
    break;
  case OSIM_FN_SIMM_SPLINE:
  case OSIM_FN_NATURAL_SPLINE:
  case OSIM_FN_PIECEWISE_LINEAR: {
    int n = f->n;
    if (x < f->x[0]) {
      v = f->y[0] + (x - f->x[0]) * f->b[0];
      g = f->b[0];
    } else if (x > f->x[n - 1]) {
      v = f->y[n - 1] + (x - f->x[n - 1]) * f->b[n - 1];
      g = f->b[n - 1];
    } else {
      int k = interval(f->x, n, x);
      double dx = x - f->x[k];
      if (f->kind == OSIM_FN_PIECEWISE_LINEAR) {
        v = f->y[k] + dx * f->b[k];
        g = f->b[k];
      } else {
        v = f->y[k] + dx * (f->b[k] + dx * (f->c[k] + dx * f->d[k]));
        g = f->b[k] + dx * (2.0 * f->c[k] + 3.0 * dx * f->d[k]);
        h = 2.0 * f->c[k] + 6.0 * dx * f->d[k];
      }
    }
    break;
  }
  case OSIM_FN_PIECEWISE_CONSTANT: {
    int n = f->n;
    if (x < f->x[0]) v = f->y[0];
    else if (x >= f->x[n - 1]) v = f->y[n - 1];
    else v = f->y[interval(f->x, n, x)];
    break;
  }
  case OSIM_FN_MULTIPLIER: {
    double ig = 0.0, ih = 0.0;
    v = f->scale * osim_function_eval(f->inner, x, &ig, &ih);
    g = f->scale * ig;
    h = f->scale * ih;
    break;
  }
  }
  if (d1) *d1 = g;
  if (d2) *d2 = h;
  return v;
}
