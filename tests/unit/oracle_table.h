/* oracle_table.h: test helpers: a minimal reader for the OpenSim .sto/.mot files of
 * ../shared/oracle (header up to "endheader", a line of column names, rows of numbers) and
 * differentiation of sampled signals. Test code only; the real reader is the data module's. */
#ifndef ORACLE_TABLE_H
#define ORACLE_TABLE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  int ncols, nrows;   /* columns include time */
  char **names;       /* ncols */
  double *v;          /* nrows x ncols, row-major */
  int in_degrees;
} Table;

static void table_free(Table *t) {
  for (int i = 0; i < t->ncols; i++) free(t->names[i]);
  free(t->names);
  free(t->v);
  memset(t, 0, sizeof *t);
}

/* 0 on success. */
static int table_read(const char *path, Table *t) {
  memset(t, 0, sizeof *t);
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  static char line[1 << 16];
  int in_header = 1;
  int cap = 0;
  while (fgets(line, sizeof line, f)) {
    size_t k = strlen(line);
    while (k && (line[k - 1] == '\n' || line[k - 1] == '\r' || line[k - 1] == '\t' || line[k - 1] == ' ')) line[--k] = 0;
    if (in_header) {
      if (strstr(line, "inDegrees=yes")) t->in_degrees = 1;
      if (strncmp(line, "endheader", 9) == 0) in_header = 2;
      else if (in_header == 2) in_header = 0;
      if (in_header == 2 && strncmp(line, "endheader", 9) != 0) in_header = 0;
      if (in_header == 2) {
        if (!fgets(line, sizeof line, f)) break;
        k = strlen(line);
        while (k && (line[k - 1] == '\n' || line[k - 1] == '\r' || line[k - 1] == '\t' || line[k - 1] == ' ')) line[--k] = 0;
        for (char *tok = strtok(line, " \t"); tok; tok = strtok(NULL, " \t")) {
          t->names = realloc(t->names, (size_t)(t->ncols + 1) * sizeof *t->names);
          t->names[t->ncols++] = strdup(tok);
        }
        in_header = 0;
      }
      continue;
    }
    if (!k) continue;
    if (t->nrows >= cap) {
      cap = cap ? 2 * cap : 256;
      t->v = realloc(t->v, (size_t)cap * (size_t)t->ncols * sizeof(double));
    }
    char *p = line;
    for (int c = 0; c < t->ncols; c++) t->v[(size_t)t->nrows * (size_t)t->ncols + (size_t)c] = strtod(p, &p);
    t->nrows++;
  }
  fclose(f);
  return t->ncols > 0 && t->nrows > 0 ? 0 : -1;
}

static int table_col(const Table *t, const char *name) {
  for (int i = 0; i < t->ncols; i++)
    if (strcmp(t->names[i], name) == 0) return i;
  return -1;
}

static double table_at(const Table *t, int row, int col) { return t->v[(size_t)row * (size_t)t->ncols + (size_t)col]; }

/* Linear interpolation of column col at time x (column 0 is time). */
static double table_interp(const Table *t, int col, double x) {
  int lo = 0, hi = t->nrows - 1;
  if (x <= table_at(t, 0, 0)) return table_at(t, 0, col);
  if (x >= table_at(t, hi, 0)) return table_at(t, hi, col);
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (table_at(t, mid, 0) <= x) lo = mid;
    else hi = mid;
  }
  double t0 = table_at(t, lo, 0), t1 = table_at(t, hi, 0);
  double w = (x - t0) / (t1 - t0);
  return (1 - w) * table_at(t, lo, col) + w * table_at(t, hi, col);
}

/* First and second derivatives at sample i of y(t) from the quintic polynomial through the six
 * or seven nearest samples (Lagrange form, exact for polynomials up to degree 5; non-uniform
 * times allowed). Near the ends the stencil shifts inwards. */
static void deriv_poly(const double *t, const double *y, int n, int i, double *d1, double *d2) {
  int w = n < 7 ? n : 7;
  int s = i - w / 2;
  if (s < 0) s = 0;
  if (s + w > n) s = n - w;
  double x = t[i];
  *d1 = *d2 = 0;
  for (int j = s; j < s + w; j++) {
    /* L_j(x) derivatives via sums over products */
    double denom = 1;
    for (int m = s; m < s + w; m++)
      if (m != j) denom *= t[j] - t[m];
    double p1 = 0, p2 = 0;
    for (int a = s; a < s + w; a++) {
      if (a == j) continue;
      double prod = 1;
      for (int m = s; m < s + w; m++)
        if (m != j && m != a) prod *= x - t[m];
      p1 += prod;
      for (int b = s; b < s + w; b++) {
        if (b == j || b == a) continue;
        double pr = 1;
        for (int m = s; m < s + w; m++)
          if (m != j && m != a && m != b) pr *= x - t[m];
        p2 += pr;
      }
    }
    *d1 += y[j] * p1 / denom;
    *d2 += y[j] * p2 / denom;
  }
}

#endif

#ifndef ORACLE_FILTER
#define ORACLE_FILTER
/* Zero-phase 3rd-order Butterworth low-pass (bilinear transform with prewarping; a first-order
 * and a second-order section, run forwards then backwards) after padding n/2 samples at each
 * end by odd reflection (y(-k) = 2 y(0) - y(k)), which keeps value and slope at the ends. This
 * is the scheme OpenSim's tools use (case 01 MANIFEST); x has n samples at rate fs. */
static void section(double *y, int n, const double *b, const double *a, int order) {
  double x1 = y[0], x2 = y[0], y1 = y[0], y2 = y[0]; /* start at rest on the first value */
  for (int i = 0; i < n; i++) {
    double x0 = y[i], v;
    if (order == 1) v = b[0] * x0 + b[1] * x1 - a[1] * y1;
    else v = b[0] * x0 + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2;
    x2 = x1, x1 = x0, y2 = y1, y1 = v;
    y[i] = v;
  }
}
static void reverse(double *y, int n) {
  for (int i = 0; i < n / 2; i++) {
    double t = y[i];
    y[i] = y[n - 1 - i], y[n - 1 - i] = t;
  }
}
static void lowpass3_zero_phase(double *x, int n, double fs, double fc) {
  int pad = n / 2, N = n + 2 * pad;
  double *y = malloc((size_t)N * sizeof *y);
  for (int i = 0; i < n; i++) y[pad + i] = x[i];
  for (int k = 1; k <= pad; k++) {
    y[pad - k] = 2 * x[0] - x[k < n ? k : n - 1];
    y[pad + n - 1 + k] = 2 * x[n - 1] - x[n - 1 - k > 0 ? n - 1 - k : 0];
  }
  double K = tan(M_PI * fc / fs);
  double b1[2] = {K / (K + 1), K / (K + 1)}, a1[2] = {1, (K - 1) / (K + 1)};
  double a0 = 1 + K + K * K;
  double b2[3] = {K * K / a0, 2 * K * K / a0, K * K / a0}, a2[3] = {1, (2 * K * K - 2) / a0, (1 - K + K * K) / a0};
  for (int pass = 0; pass < 2; pass++) {
    section(y, N, b1, a1, 1);
    section(y, N, b2, a2, 2);
    reverse(y, N);
  }
  for (int i = 0; i < n; i++) x[i] = y[pad + i];
  free(y);
}
#endif
