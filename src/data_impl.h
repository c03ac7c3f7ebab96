/* data_impl.h: helpers shared by the data module's files (not part of the public API). */
#ifndef HYPOLOAD_DATA_IMPL_H
#define HYPOLOAD_DATA_IMPL_H

#include <stddef.h>

#include "hypoload/data.h"

/* Fills e (may be NULL) with "file:line:col: message"; line/col 0 are left out. Returns status. */
int data_fail(DataError *e, int status, const char *file, size_t line, size_t col,
              const char *fmt, ...) __attribute__((format(printf, 6, 7)));

/* Band matrix in LAPACK dgbsv layout: n columns of ldab = 2*kl + ku + 1 entries; A(i,j) lives at
 * ab[j*ldab + kl + ku + i - j] for max(0, j-ku) <= i <= min(n-1, j+kl). */
static inline double *data_band_at(double *ab, int kl, int ku, size_t i, size_t j) {
  size_t ldab = (size_t)(2 * kl + ku + 1);
  return &ab[j * ldab + (size_t)(kl + ku) + i - j];
}
/* Solves A x = b in place (b: nrhs columns of length n) by Gaussian elimination with partial
 * pivoting; ab is overwritten. Returns 0, or -1 on a zero pivot. */
int data_band_solve(size_t n, int kl, int ku, double *ab, double *b, size_t nrhs);
/* The last step of every spline fit: solves the band system (n unknowns) for s->coef and frees
 * ab; on success *out = s and 0, on a zero pivot s is freed and DATA_ERR_NUMERIC returned. */
struct DataSpline;
int data_spline_solve(struct DataSpline *s, size_t n, int kl, int ku, double *ab, struct DataSpline **out);

/* Nonzero B-spline basis functions of degree k at x in knot span mu (knots[mu] <= x <
 * knots[mu+1]) and their derivatives 0..nd: ders[d*(k+1) + r] is the d-th derivative of
 * B_{mu-k+r}. nd <= k <= 7. */
void data_basis_ders(const double *knots, int k, size_t mu, double x, int nd, double *ders);
/* Knot span for x: the mu in [k, ncoef-1] with knots[mu] <= x < knots[mu+1], clamped. */
size_t data_find_span(const double *knots, int k, size_t ncoef, double x);
/* Allocates a spline with ncoef coefficients and ncoef + k + 1 knots (uninitialised). */
DataSpline *data_spline_alloc(int k, size_t ncoef);

#endif
