/* data_impl.h: helpers shared by the data module's files (not part of the public API). */
#ifndef HYPOLOAD_DATA_IMPL_H
#define HYPOLOAD_DATA_IMPL_H

#include <stddef.h>

#include "hypoload/error.h"
#include "hypoload/data.h"

/* Fills e (may be NULL) with "file:line:col: message"; line/col 0 are left out. Returns status. */
int data_fail(HlError *e, int status, const char *file, size_t line, size_t col,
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
 * ab; on success *out = s and 0, on a zero pivot s is freed and HL_ERR_NUMERIC returned. */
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

/* ---- text tables (data_scan.c, data_table.c, data_storage.c, data_trc.c) ------------------- */

/* The lines of one file, handed out one at a time. */
typedef struct {
  const char *name;
  const char *buf, *end; /* whole file */
  const char *p;         /* next line start */
  size_t line;           /* number of the line last returned (1-based) */
  int crlf;
} DataLines;

/* One field of a label line. */
typedef struct {
  const char *b, *e;
  size_t col; /* 1-based character column */
} DataField;

/* data_scan_number results. */
enum { NUM_OK, NUM_BAD, NUM_NONFINITE };

/* Scans one decimal number in [p, end) followed by a separator or end; *after past it. */
int data_scan_number(const char *p, const char *end, const char **after, double *v);
/* Next line [*b, *e) without its terminator; 0 at end of file. */
int data_next_line(DataLines *L, const char **b, const char **e);
const char *data_skip_ws(const char *p, const char *e); /* past blanks */
const char *data_rtrim(const char *b, const char *e);   /* end without trailing blanks */
int data_blank(const char *b, const char *e);           /* only blanks in [b, e) */
/* Fields of a label line (tabs, commas when sep is ',', else whitespace); returns the count. */
size_t data_split_fields(const char *b, const char *e, char sep, DataField *f, size_t max);

/* State of one table being read. */
typedef struct {
  DataLines L;
  DataTable *t;
  HlError *err;
  DataReadOptions opt;
  /* growable row-major values: time then ncols values per row */
  double *rows;         /* .trc rows, row-major */
  double *cols;         /* .mot/.sto/.csv: column-major with stride nrows, in the table's arena */
  size_t nrows, cap;
  DataField *fields;
  size_t maxfields;
  int vec3; /* DataType=Vec3: each label has three comma-separated values */
  size_t nblank;
  double dtmin, dtmax;
} DataReader;

int data_reader_oom(DataReader *R); /* the out-of-memory error; returns its status */
/* Room for n fields in R->fields; 0 or -1. */
int data_reader_fields(DataReader *R, size_t n);
/* Adds a note (a warning kept with the table); 0 or -1 when out of memory. */
int data_table_note(DataTable *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Adds a header key = value pair; 0 or -1 when out of memory. */
int data_table_key(DataTable *t, const char *kb, const char *ke, const char *vb, const char *ve);
const char *data_key_value(const DataTable *t, const char *key); /* NULL if absent */
/* Finds two equal names: 1 with the indices in *later and *earlier, 0 if none, -1 on OOM. */
int data_find_duplicate(Arena *a, const char **names, size_t n, size_t *later, size_t *earlier);

int data_storage_parse(DataReader *R); /* .mot/.sto/CSV header and rows */
int data_trc_parse(DataReader *R);     /* .trc header and rows */
int data_storage_write(const DataTable *t, const char *path, int in_degrees, int csv, HlError *err);
int data_trc_write(const DataTable *t, const char *path, HlError *err);

#endif
