/* data_storage.c: OpenSim Storage (.mot/.sto, Storage and SIMM headers) and CSV: reading and
 * writing. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "hypoload/arena.h"
#include "data_impl.h"

/* Labels: stores names (time excluded) and checks them. fields[ti] is the time label. */
static int set_labels(DataReader *R, DataField *f, size_t nf, size_t ti, size_t first, size_t line) {
  DataTable *t = R->t;
  size_t nc = nf - first;
  t->ncols = nc;
  t->names = arena_calloc(&t->arena, nc ? nc : 1, sizeof *t->names);
  t->units = arena_calloc(&t->arena, nc ? nc : 1, sizeof *t->units);
  if (!t->names || !t->units) return data_reader_oom(R);
  (void)ti;
  for (size_t c = 0; c < nc; c++) {
    DataField *g = &f[first + c];
    if (g->b == g->e)
      return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, line, g->col,
                       "empty column label (column %zu); expected a name", first + c + 1);
    char *s = arena_strndup(&t->arena, g->b, (size_t)(g->e - g->b));
    if (!s) return data_reader_oom(R);
    t->names[c] = s;
  }
  size_t c, d;
  int dup = data_find_duplicate(&t->arena, t->names, nc, &c, &d);
  if (dup < 0) return data_reader_oom(R);
  if (dup)
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, line, f[first + c].col,
                     "duplicate column label '%s' (also column %zu)", t->names[c], first + d + 1);
  return 0;
}

/* Data rows of a .mot/.sto/CSV file: whitespace (or comma) separated numbers, parsed in one
 * pass straight into column-major storage (column c of row r at cols[c*cap + r]; time is
 * column 0). The capacity is estimated from the first row's length and grown if needed. */
static int read_numeric_rows(DataReader *R, char sep) {
  DataTable *t = R->t;
  size_t w = t->ncols + 1;
  const char *p = R->L.p, *end = R->L.end;
  const char *nl = memchr(p, '\n', (size_t)(end - p));
  size_t first = nl ? (size_t)(nl - p) + 1 : (size_t)(end - p) + 1;
  size_t cap = (size_t)(end - p) / (first > 8 ? first : 8) * 21 / 20 + 16;
  if (cap > SIZE_MAX / sizeof(double) / w) return data_reader_oom(R);
  double *cols = arena_alloc(&t->arena, cap * w * sizeof(double));
  if (!cols) return data_reader_oom(R);
  size_t n = 0, wr = w; /* values per row: w, or fewer when trailing columns are missing */
  double tprev = 0;
  const int comma = R->vec3; /* Vec3 tables: "x,y,z" inside a tab-separated field */
#define IS_SPACE(ch) ((ch) == ' ' || (ch) == '\t' || (ch) == '\r' || (comma && (ch) == ','))
  while (p < end) {
    const char *ls = p; /* line start */
    R->L.line++;
    while (p < end && IS_SPACE(*p)) p++;
    if (p >= end) break;
    if (*p == '\n') {
      R->nblank++;
      p++;
      continue;
    }
    if (n == cap) {
      size_t nc = cap + cap / 2 + 1024;
      if (nc > SIZE_MAX / sizeof(double) / w) return data_reader_oom(R);
      double *g = arena_alloc(&t->arena, nc * w * sizeof(double));
      if (!g) return data_reader_oom(R);
      for (size_t c = 0; c < w; c++) memcpy(g + c * nc, cols + c * cap, n * sizeof(double));
      cols = g;
      cap = nc;
    }
    size_t k = 0;
    for (;;) {
      if (k >= wr)
        return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, (size_t)(p - ls) + 1,
                         wr == w ? "ragged row: more values than the %zu column labels"
                                 : "ragged row: more values than the %zu of the first row",
                         wr);
      const char *q;
      double v = 0;
      int r = data_scan_number(p, end, &q, &v);
      if (r != NUM_OK) {
        const char *qe = q;
        while (qe < end && *qe != ' ' && *qe != '\t' && *qe != ',' && *qe != '\n' && *qe != '\r') qe++;
        const char *what = k == 0 ? "time" : t->names[k - 1];
        return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, (size_t)(p - ls) + 1,
                         r == NUM_NONFINITE ? "non-finite value '%.*s' in column '%s'"
                                            : "malformed number '%.*s' in column '%s'; expected a decimal number",
                         (int)(qe - p > 40 ? 40 : qe - p), p, what);
      }
      cols[k * cap + n] = v;
      k++;
      p = q;
      while (p < end && IS_SPACE(*p)) p++;
      if (p >= end || *p == '\n') break;
      if (sep) {
        if (*p != sep)
          return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, (size_t)(p - ls) + 1,
                           "expected ',' between values");
        p++;
        while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) p++;
      }
    }
    if (k < wr && n == 0 && k >= 2) {
      /* the first row lacks trailing columns: accept it if every row does (checked below) */
      wr = k;
    } else if (k < wr) {
      const char *le = p;
      while (le > ls && (le[-1] == ' ' || le[-1] == '\t' || le[-1] == '\r')) le--;
      return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, (size_t)(le - ls) + 1,
                       "ragged row: %zu values, expected %zu (time and %zu columns; missing '%s')", k, wr,
                       wr - 1, t->names[k - (k > 0)]);
    }
    double tv = cols[n];
    if (n > 0) {
      double dt = tv - tprev;
      if (!(dt > 0)) {
        const char *f = ls;
        while (*f == ' ' || *f == '\t') f++;
        return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, (size_t)(f - ls) + 1,
                         "time %.10g does not increase (previous row %.10g)", tv, tprev);
      }
      if (dt < R->dtmin) R->dtmin = dt;
      if (dt > R->dtmax) R->dtmax = dt;
    }
    tprev = tv;
    n++;
    if (p < end) p++; /* the '\n' */
  }
#undef IS_SPACE
  R->L.p = end;
  if (wr < w) {
    if (data_table_note(t, "columns '%s'..'%s' have no values in any row (missing trailing columns); dropped",
                 t->names[wr - 1], t->names[w - 2]))
      return data_reader_oom(R);
    t->ncols = wr - 1;
  }
  /* compact to stride n; moving columns in increasing order never overwrites a later source */
  for (size_t c = 1; c < wr; c++) memmove(cols + c * n, cols + c * cap, n * sizeof(double));
  R->cols = cols;
  R->nrows = n;
  return 0;
}


int data_storage_parse(DataReader *R) {
  DataTable *t = R->t;
  const char *b, *e;
  int have_end = 0, first = 1;
  t->header = DATA_HDR_STORAGE;
  const char *save_p = R->L.p;
  /* Headerless: the first non-blank line starts with "time". */
  while (data_next_line(&R->L, &b, &e)) {
    if (data_blank(b, e)) continue;
    const char *p = data_skip_ws(b, e);
    if (p < e && *p == '"') p++;
    if ((size_t)(e - p) >= 4 && strncasecmp(p, "time", 4) == 0 &&
        (e - p == 4 || p[4] == '\t' || p[4] == ' ' || p[4] == ',' || p[4] == '"')) {
      R->L.p = save_p;
      R->L.line = 0;
      t->header = DATA_HDR_NONE;
      have_end = 1;
    }
    break;
  }
  if (t->header != DATA_HDR_NONE) {
    R->L.p = save_p;
    R->L.line = 0;
    int trailing_tabs = 0;
    while (data_next_line(&R->L, &b, &e)) {
      const char *te = data_rtrim(b, e);
      if (te != e && te > b) trailing_tabs = 1;
      const char *p = data_skip_ws(b, te);
      if (p == te) {
        first = 0;
        continue;
      }
      if ((size_t)(te - p) == 9 && strncasecmp(p, "endheader", 9) == 0) {
        have_end = 1;
        break;
      }
      const char *eq = memchr(p, '=', (size_t)(te - p));
      if (first && !eq) {
        if ((size_t)(te - p) > 5 && strncasecmp(p, "name", 4) == 0 && (p[4] == ' ' || p[4] == '\t'))
          t->header = DATA_HDR_SIMM;
        t->title = arena_strndup(&t->arena, p, (size_t)(te - p));
        if (!t->title) return data_reader_oom(R);
        if (t->header == DATA_HDR_SIMM) {
          const char *v = data_skip_ws(p + 4, te);
          if (data_table_key(t, p, p + 4, v, te)) return data_reader_oom(R);
        }
      } else if (eq) {
        const char *ke = data_rtrim(p, eq);
        const char *vb = data_skip_ws(eq + 1, te);
        if (data_table_key(t, p, ke, vb, te)) return data_reader_oom(R);
      } else if (t->header == DATA_HDR_SIMM) {
        const char *q = p;
        while (q < te && *q != ' ' && *q != '\t') q++;
        if (data_table_key(t, p, q, data_skip_ws(q, te), te)) return data_reader_oom(R);
      }
      /* other lines are free text */
      first = 0;
    }
    if (!have_end)
      return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line ? R->L.line : 1, 0,
                       "missing 'endheader' line (and the first line is not a 'time' column label)");
    if (trailing_tabs && data_table_note(t, "header lines end in tab/space runs (ignored)")) return data_reader_oom(R);
  }
  /* column labels */
  size_t label_line = 0;
  while (data_next_line(&R->L, &b, &e)) {
    e = data_rtrim(b, e);
    if (!data_blank(b, e)) {
      label_line = R->L.line;
      break;
    }
  }
  if (!label_line)
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line + 1, 0,
                     "missing column labels after the header; expected 'time' and column names");
  char sep = R->opt.format == DATA_FMT_CSV ? ',' : memchr(b, '\t', (size_t)(e - b)) ? '\t' : 0;
  size_t nf = data_split_fields(b, e, sep, NULL, 0);
  if (data_reader_fields(R, nf + 1)) return data_reader_oom(R);
  nf = data_split_fields(b, e, sep, R->fields, R->maxfields);
  if (nf == 0 || (size_t)(R->fields[0].e - R->fields[0].b) != 4 ||
      strncasecmp(R->fields[0].b, "time", 4) != 0) {
    const DataField *f0 = &R->fields[0];
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, label_line, nf ? f0->col : 1,
                     "expected 'time' as the first column label, found '%.*s'",
                     nf ? (int)(f0->e - f0->b > 40 ? 40 : f0->e - f0->b) : 0, nf ? f0->b : "");
  }
  int st = set_labels(R, R->fields, nf, 0, 1, label_line);
  if (st) return st;
  const char *dtype = data_key_value(t, "DataType");
  if (dtype && strcasecmp(dtype, "Vec3") == 0 && R->opt.format != DATA_FMT_CSV) {
    /* OpenSim 4 Vec3 tables (markers, forces): label L holds "x,y,z"; columns L_x, L_y, L_z */
    size_t nc = t->ncols * 3;
    const char **names = arena_calloc(&t->arena, nc + 1, sizeof *names);
    const char **units = arena_calloc(&t->arena, nc + 1, sizeof *units);
    if (!names || !units) return data_reader_oom(R);
    for (size_t c = 0; c < nc; c++) {
      char buf[300];
      snprintf(buf, sizeof buf, "%.280s_%c", t->names[c / 3], "xyz"[c % 3]);
      if (!(names[c] = arena_strdup(&t->arena, buf))) return data_reader_oom(R);
    }
    t->names = names;
    t->units = units;
    t->ncols = nc;
    R->vec3 = 1;
  } else if (dtype && strcasecmp(dtype, "double") != 0) {
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, 0, 0,
                     "DataType=%s is not supported; expected double or Vec3", dtype);
  }
  return read_numeric_rows(R, R->opt.format == DATA_FMT_CSV ? ',' : 0);
}


/* .mot/.sto (a Storage header) or CSV (csv nonzero: no header, commas). */
int data_storage_write(const DataTable *t, const char *path, int in_degrees, int csv, HlError *err) {
  FILE *f = fopen(path, "w");
  if (!f) return data_fail(err, HL_ERR_IO, path, 0, 0, "cannot create: %s", strerror(errno));
  const char *title = t->title && *t->title ? t->title : "hypoload";
  char sep = csv ? ',' : '\t';
  if (!csv)
    fprintf(f, "%s\nversion=1\nnRows=%zu\nnColumns=%zu\ninDegrees=%s\n%sendheader\n", title, t->nrows,
            t->ncols + 1, in_degrees ? "yes" : "no", t->extra_header ? t->extra_header : "");
  fputs("time", f);
  for (size_t c = 0; c < t->ncols; c++) fprintf(f, "%c%s", sep, t->names[c]);
  fputc('\n', f);
  int dg = t->digits > 0 && t->digits < 17 ? t->digits : 17;
  for (size_t r = 0; r < t->nrows; r++) {
    fprintf(f, "%.17g", t->time[r]);
    for (size_t c = 0; c < t->ncols; c++) {
      double v = t->data[c * t->nrows + r];
      const char *u = t->units[c] ? t->units[c] : "";
      if (in_degrees && strncmp(u, "rad", 3) == 0) v *= 180.0 / M_PI;
      fprintf(f, "%c%.*g", sep, dg, v);
    }
    fputc('\n', f);
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return data_fail(err, HL_ERR_IO, path, 0, 0, "write error");
  return 0;
}
