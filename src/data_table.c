/* data_table.c: reading and writing OpenSim .mot/.sto (Storage and SIMM headers), .trc and CSV. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "data_impl.h"

const char *data_status_message(int status) {
  switch (status) {
#define DATA_CASE(name, code, msg) \
  case code:                       \
    return msg;
    DATA_STATUS_LIST(DATA_CASE)
#undef DATA_CASE
  }
  return "unknown status";
}

int data_fail(DataError *e, int status, const char *file, size_t line, size_t col,
              const char *fmt, ...) {
  if (!e) return status;
  e->status = status;
  int k;
  if (line && col)
    k = snprintf(e->msg, sizeof e->msg, "%s:%zu:%zu: ", file ? file : "?", line, col);
  else if (line)
    k = snprintf(e->msg, sizeof e->msg, "%s:%zu: ", file ? file : "?", line);
  else
    k = snprintf(e->msg, sizeof e->msg, "%s: ", file ? file : "?");
  if (k < 0) k = 0;
  if ((size_t)k >= sizeof e->msg) k = (int)sizeof e->msg - 1;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(e->msg + k, sizeof e->msg - (size_t)k, fmt, ap);
  va_end(ap);
  return status;
}

/* ---- units ----------------------------------------------------------------------------- */

static int ends_with(const char *s, size_t n, const char *suf) {
  size_t m = strlen(suf);
  return n >= m && strncasecmp(s + n - m, suf, m) == 0;
}

const char *data_guess_unit(const char *name, int in_degrees, int *is_angle) {
  size_t n = strlen(name);
  int rate = 0; /* 1: per second, 2: per second squared */
  if (ends_with(name, n, "/speed") || ends_with(name, n, "_u") || ends_with(name, n, "_speed") ||
      ends_with(name, n, "_vel")) {
    rate = 1;
    n -= ends_with(name, n, "/speed") ? 6 : ends_with(name, n, "_speed") ? 6
         : ends_with(name, n, "_vel")                                    ? 4
                                                                         : 2;
  } else if (ends_with(name, n, "_acc") || ends_with(name, n, "/accel")) {
    rate = 2;
    n -= ends_with(name, n, "_acc") ? 4 : 6;
  } else if (ends_with(name, n, "/value")) {
    n -= 6;
  }
  if (is_angle) *is_angle = 0;
  char low[256];
  size_t m = n < sizeof low - 1 ? n : sizeof low - 1;
  for (size_t i = 0; i < m; i++) low[i] = (char)tolower((unsigned char)name[i]);
  low[m] = 0;
  if (ends_with(low, m, "_px") || ends_with(low, m, "_py") || ends_with(low, m, "_pz"))
    return "m";
  if (strstr(low, "force")) return "N";
  if (strstr(low, "torque") || strstr(low, "moment")) return "N*m";
  const char *lin[] = {"m", "m/s", "m/s^2"}, *ang[] = {"rad", "rad/s", "rad/s^2"};
  if (ends_with(low, m, "_tx") || ends_with(low, m, "_ty") || ends_with(low, m, "_tz"))
    return lin[rate];
  /* muscle and energy quantities are never angles, whatever inDegrees says */
  static const char *not_angles[] = {"activation", "excitation", "length", "fiber", "tendon",
                                     "power", "energy", "metabolic", "control", "state_"};
  for (size_t i = 0; i < sizeof not_angles / sizeof *not_angles; i++)
    if (strstr(low, not_angles[i])) return "";
  if (in_degrees == 1) {
    if (is_angle) *is_angle = 1;
    return ang[rate];
  }
  return "";
}

/* ---- number scanning --------------------------------------------------------------------- */

static const double pow10_tab[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

enum { NUM_OK, NUM_BAD, NUM_NONFINITE };

/* Scans one decimal number in [p, end) that must be followed by a separator or end.
 * Fast path (Clinger): a mantissa below 2^53 times 10^e with |e| <= 22 is exact after one
 * correctly rounded multiplication or division; other numbers go to strtod. */
static int scan_number(const char *p, const char *end, const char **after, double *v) {
  const char *s = p;
  int neg = 0;
  if (p < end && (*p == '-' || *p == '+')) neg = (*p++ == '-');
  uint64_t mant = 0;
  int digits = 0, exp10 = 0, any = 0;
  while (p < end && *p >= '0' && *p <= '9') {
    if (digits < 19) {
      mant = mant * 10 + (uint64_t)(*p - '0');
      if (mant) digits++;
    } else {
      exp10++;
    }
    p++;
    any = 1;
  }
  if (p < end && *p == '.') {
    p++;
    while (p < end && *p >= '0' && *p <= '9') {
      if (digits < 19) {
        mant = mant * 10 + (uint64_t)(*p - '0');
        if (mant) digits++;
        exp10--;
      }
      p++;
      any = 1;
    }
  }
  if (!any) {
    /* nan, inf, infinity in any case */
    const char *q = s + (s < end && (*s == '-' || *s == '+'));
    size_t left = (size_t)(end - q);
    if ((left >= 3 && strncasecmp(q, "nan", 3) == 0) || (left >= 3 && strncasecmp(q, "inf", 3) == 0)) {
      *after = q + 3;
      return NUM_NONFINITE;
    }
    *after = p;
    return NUM_BAD;
  }
  if (p < end && (*p == 'e' || *p == 'E')) {
    p++;
    int eneg = 0, e = 0, edig = 0;
    if (p < end && (*p == '-' || *p == '+')) eneg = (*p++ == '-');
    while (p < end && *p >= '0' && *p <= '9') {
      if (e < 100000) e = e * 10 + (*p - '0');
      p++;
      edig = 1;
    }
    if (!edig) {
      *after = p;
      return NUM_BAD;
    }
    exp10 += eneg ? -e : e;
  }
  *after = p;
  if (p < end && !(*p == ' ' || *p == '\t' || *p == ',' || *p == '\r' || *p == '\n'))
    return NUM_BAD;
  double x;
  if (digits < 19 && mant < ((uint64_t)1 << 53) && exp10 >= -22 && exp10 <= 22) {
    x = (double)mant;
    x = exp10 < 0 ? x / pow10_tab[-exp10] : x * pow10_tab[exp10];
  } else if (mant == 0) {
    x = 0.0;
  } else {
    char buf[400];
    size_t len = (size_t)(p - s);
    if (len >= sizeof buf) return NUM_BAD;
    memcpy(buf, s, len);
    buf[len] = 0;
    errno = 0;
    x = strtod(buf, NULL);
    if (!isfinite(x)) return NUM_NONFINITE;
    *v = x; /* strtod kept the sign */
    return NUM_OK;
  }
  *v = neg ? -x : x;
  return NUM_OK;
}

/* ---- line splitting ------------------------------------------------------------------------ */

typedef struct {
  const char *name;
  const char *buf, *end; /* whole file */
  const char *p;         /* next line start */
  size_t line;           /* number of the line last returned (1-based) */
  int crlf;
} Lines;

/* Next line [*b, *e) without its line terminator; 0 at end of file. */
static int next_line(Lines *L, const char **b, const char **e) {
  if (L->p >= L->end) return 0;
  const char *s = L->p;
  const char *nl = memchr(s, '\n', (size_t)(L->end - s));
  const char *t = nl ? nl : L->end;
  L->p = nl ? nl + 1 : L->end;
  if (t > s && t[-1] == '\r') {
    t--;
    L->crlf = 1;
  }
  L->line++;
  *b = s;
  *e = t;
  return 1;
}

static const char *skip_ws(const char *p, const char *e) {
  while (p < e && (*p == ' ' || *p == '\t' || *p == '\r')) p++;
  return p;
}
static const char *rtrim(const char *b, const char *e) {
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) e--;
  return e;
}
static int blank(const char *b, const char *e) { return skip_ws(b, e) == e; }

/* Splits a label line into fields: tab-separated when it has tabs (fields trimmed; empty
 * fields kept), comma-separated for CSV, else whitespace-separated. Returns the count;
 * trailing empty fields are dropped. */
typedef struct {
  const char *b, *e;
  size_t col; /* 1-based character column */
} Field;
static size_t split_fields(const char *b, const char *e, char sep, Field *f, size_t max) {
  size_t n = 0;
  const char *line = b;
  if (sep == 0) {
    for (const char *p = b; p < e;) {
      p = skip_ws(p, e);
      if (p >= e) break;
      const char *q = p;
      while (q < e && *q != ' ' && *q != '\t') q++;
      if (n < max) f[n] = (Field){p, q, (size_t)(p - line) + 1};
      n++;
      p = q;
    }
    return n;
  }
  const char *p = b;
  for (;;) {
    const char *q = p;
    while (q < e && *q != sep) q++;
    const char *fb = skip_ws(p, q), *fe = rtrim(fb, q);
    if (fe > fb && *fb == '"' && fe[-1] == '"' && fe - fb >= 2) {
      fb++;
      fe--;
    }
    if (n < max) f[n] = (Field){fb, fe, (size_t)(fb - line) + 1};
    n++;
    if (q >= e) break;
    p = q + 1;
  }
  while (n > 0 && n <= max && f[n - 1].b == f[n - 1].e) n--;
  return n;
}

/* ---- the reader ------------------------------------------------------------------------------ */

typedef struct {
  Lines L;
  DataTable *t;
  DataError *err;
  DataReadOptions opt;
  /* growable row-major values: time then ncols values per row */
  double *rows;         /* .trc rows, row-major */
  double *cols;         /* .mot/.sto/.csv: column-major with stride nrows, in the table's arena */
  size_t nrows, cap;
  Field *fields;
  size_t maxfields;
  int vec3; /* DataType=Vec3: each label has three comma-separated values */
  size_t nblank;
  double dtmin, dtmax;
} Reader;

static int oom(Reader *R) {
  return data_fail(R->err, DATA_ERR_NOMEM, R->L.name, 0, 0, "out of memory while reading");
}

static int add_note(DataTable *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int add_note(DataTable *t, const char *fmt, ...) {
  char buf[300];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  const char **nn = arena_alloc(&t->arena, (t->nnotes + 1) * sizeof *nn);
  char *s = arena_strdup(&t->arena, buf);
  if (!nn || !s) return -1;
  if (t->nnotes) memcpy(nn, t->notes, t->nnotes * sizeof *nn);
  nn[t->nnotes++] = s;
  t->notes = nn;
  return 0;
}

static int add_key(DataTable *t, const char *kb, const char *ke, const char *vb, const char *ve) {
  const char **k = arena_alloc(&t->arena, (t->nkeys + 1) * sizeof *k);
  const char **v = arena_alloc(&t->arena, (t->nkeys + 1) * sizeof *v);
  char *ks = arena_strndup(&t->arena, kb, (size_t)(ke - kb));
  char *vs = arena_strndup(&t->arena, vb, (size_t)(ve - vb));
  if (!k || !v || !ks || !vs) return -1;
  if (t->nkeys) {
    memcpy(k, t->keys, t->nkeys * sizeof *k);
    memcpy(v, t->values, t->nkeys * sizeof *v);
  }
  k[t->nkeys] = ks;
  v[t->nkeys] = vs;
  t->nkeys++;
  t->keys = k;
  t->values = v;
  return 0;
}

static const char *key_value(const DataTable *t, const char *key) {
  for (size_t i = 0; i < t->nkeys; i++)
    if (strcasecmp(t->keys[i], key) == 0) return t->values[i];
  return NULL;
}

static int ensure_fields(Reader *R, size_t n) {
  if (n <= R->maxfields) return 0;
  size_t m = n + 64;
  Field *f = hl_realloc(R->fields, m * sizeof *f);
  if (!f) return -1;
  R->fields = f;
  R->maxfields = m;
  return 0;
}

/* Sorts (name, index) pairs to find a repeated label in O(n log n): returns 1 with *later and
 * *earlier the indices of the first repeat in file order, 0 if none, -1 on no memory. */
typedef struct {
  const char *name;
  size_t ix;
} NameIx;
static int cmp_name_ix(const void *a, const void *b) {
  const NameIx *x = a, *y = b;
  int r = strcmp(x->name, y->name);
  return r ? r : (x->ix > y->ix) - (x->ix < y->ix);
}
static int find_duplicate(Arena *a, const char **names, size_t n, size_t *later, size_t *earlier) {
  if (n < 2) return 0;
  NameIx *v = arena_alloc(a, n * sizeof *v);
  if (!v) return -1;
  for (size_t i = 0; i < n; i++) v[i] = (NameIx){names[i], i};
  qsort(v, n, sizeof *v, cmp_name_ix);
  int found = 0;
  for (size_t i = 1; i < n; i++)
    if (strcmp(v[i].name, v[i - 1].name) == 0 && (!found || v[i].ix < *later)) {
      *later = v[i].ix;
      *earlier = v[i - 1].ix;
      found = 1;
    }
  return found;
}

/* Labels: stores names (time excluded) and checks them. fields[ti] is the time label. */
static int set_labels(Reader *R, Field *f, size_t nf, size_t ti, size_t first, size_t line) {
  DataTable *t = R->t;
  size_t nc = nf - first;
  t->ncols = nc;
  t->names = arena_calloc(&t->arena, nc ? nc : 1, sizeof *t->names);
  t->units = arena_calloc(&t->arena, nc ? nc : 1, sizeof *t->units);
  if (!t->names || !t->units) return oom(R);
  (void)ti;
  for (size_t c = 0; c < nc; c++) {
    Field *g = &f[first + c];
    if (g->b == g->e)
      return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, line, g->col,
                       "empty column label (column %zu); expected a name", first + c + 1);
    char *s = arena_strndup(&t->arena, g->b, (size_t)(g->e - g->b));
    if (!s) return oom(R);
    t->names[c] = s;
  }
  size_t c, d;
  int dup = find_duplicate(&t->arena, t->names, nc, &c, &d);
  if (dup < 0) return oom(R);
  if (dup)
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, line, f[first + c].col,
                     "duplicate column label '%s' (also column %zu)", t->names[c], first + d + 1);
  return 0;
}

static int push_row(Reader *R, const double *vals) {
  size_t w = R->t->ncols + 1;
  if (R->nrows == R->cap) {
    size_t cap = R->cap ? R->cap * 2 : 1024;
    if (cap > SIZE_MAX / (w * sizeof(double))) return -1;
    double *r = hl_realloc(R->rows, cap * w * sizeof(double));
    if (!r) return -1;
    R->rows = r;
    R->cap = cap;
  }
  memcpy(R->rows + R->nrows * w, vals, w * sizeof(double));
  R->nrows++;
  return 0;
}

/* Data rows of a .mot/.sto/CSV file: whitespace (or comma) separated numbers, parsed in one
 * pass straight into column-major storage (column c of row r at cols[c*cap + r]; time is
 * column 0). The capacity is estimated from the first row's length and grown if needed. */
static int read_numeric_rows(Reader *R, char sep) {
  DataTable *t = R->t;
  size_t w = t->ncols + 1;
  const char *p = R->L.p, *end = R->L.end;
  const char *nl = memchr(p, '\n', (size_t)(end - p));
  size_t first = nl ? (size_t)(nl - p) + 1 : (size_t)(end - p) + 1;
  size_t cap = (size_t)(end - p) / (first > 8 ? first : 8) * 21 / 20 + 16;
  if (cap > SIZE_MAX / sizeof(double) / w) return oom(R);
  double *cols = arena_alloc(&t->arena, cap * w * sizeof(double));
  if (!cols) return oom(R);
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
      if (nc > SIZE_MAX / sizeof(double) / w) return oom(R);
      double *g = arena_alloc(&t->arena, nc * w * sizeof(double));
      if (!g) return oom(R);
      for (size_t c = 0; c < w; c++) memcpy(g + c * nc, cols + c * cap, n * sizeof(double));
      cols = g;
      cap = nc;
    }
    size_t k = 0;
    for (;;) {
      if (k >= wr)
        return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, (size_t)(p - ls) + 1,
                         wr == w ? "ragged row: more values than the %zu column labels"
                                 : "ragged row: more values than the %zu of the first row",
                         wr);
      const char *q;
      double v = 0;
      int r = scan_number(p, end, &q, &v);
      if (r != NUM_OK) {
        const char *qe = q;
        while (qe < end && *qe != ' ' && *qe != '\t' && *qe != ',' && *qe != '\n' && *qe != '\r') qe++;
        const char *what = k == 0 ? "time" : t->names[k - 1];
        return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, (size_t)(p - ls) + 1,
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
          return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, (size_t)(p - ls) + 1,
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
      return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, (size_t)(le - ls) + 1,
                       "ragged row: %zu values, expected %zu (time and %zu columns; missing '%s')", k, wr,
                       wr - 1, t->names[k - (k > 0)]);
    }
    double tv = cols[n];
    if (n > 0) {
      double dt = tv - tprev;
      if (!(dt > 0)) {
        const char *f = ls;
        while (*f == ' ' || *f == '\t') f++;
        return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, (size_t)(f - ls) + 1,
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
    if (add_note(t, "columns '%s'..'%s' have no values in any row (missing trailing columns); dropped",
                 t->names[wr - 1], t->names[w - 2]))
      return oom(R);
    t->ncols = wr - 1;
  }
  /* compact to stride n; moving columns in increasing order never overwrites a later source */
  for (size_t c = 1; c < wr; c++) memmove(cols + c * n, cols + c * cap, n * sizeof(double));
  R->cols = cols;
  R->nrows = n;
  return 0;
}

static int parse_storage(Reader *R) {
  DataTable *t = R->t;
  const char *b, *e;
  int have_end = 0, first = 1;
  t->header = DATA_HDR_STORAGE;
  const char *save_p = R->L.p;
  /* Headerless: the first non-blank line starts with "time". */
  while (next_line(&R->L, &b, &e)) {
    if (blank(b, e)) continue;
    const char *p = skip_ws(b, e);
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
    while (next_line(&R->L, &b, &e)) {
      const char *te = rtrim(b, e);
      if (te != e && te > b) trailing_tabs = 1;
      const char *p = skip_ws(b, te);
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
        if (!t->title) return oom(R);
        if (t->header == DATA_HDR_SIMM) {
          const char *v = skip_ws(p + 4, te);
          if (add_key(t, p, p + 4, v, te)) return oom(R);
        }
      } else if (eq) {
        const char *ke = rtrim(p, eq);
        const char *vb = skip_ws(eq + 1, te);
        if (add_key(t, p, ke, vb, te)) return oom(R);
      } else if (t->header == DATA_HDR_SIMM) {
        const char *q = p;
        while (q < te && *q != ' ' && *q != '\t') q++;
        if (add_key(t, p, q, skip_ws(q, te), te)) return oom(R);
      }
      /* other lines are free text */
      first = 0;
    }
    if (!have_end)
      return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line ? R->L.line : 1, 0,
                       "missing 'endheader' line (and the first line is not a 'time' column label)");
    if (trailing_tabs && add_note(t, "header lines end in tab/space runs (ignored)")) return oom(R);
  }
  /* column labels */
  size_t label_line = 0;
  while (next_line(&R->L, &b, &e)) {
    e = rtrim(b, e);
    if (!blank(b, e)) {
      label_line = R->L.line;
      break;
    }
  }
  if (!label_line)
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line + 1, 0,
                     "missing column labels after the header; expected 'time' and column names");
  char sep = R->opt.format == DATA_FMT_CSV ? ',' : memchr(b, '\t', (size_t)(e - b)) ? '\t' : 0;
  size_t nf = split_fields(b, e, sep, NULL, 0);
  if (ensure_fields(R, nf + 1)) return oom(R);
  nf = split_fields(b, e, sep, R->fields, R->maxfields);
  if (nf == 0 || (size_t)(R->fields[0].e - R->fields[0].b) != 4 ||
      strncasecmp(R->fields[0].b, "time", 4) != 0) {
    const Field *f0 = &R->fields[0];
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, label_line, nf ? f0->col : 1,
                     "expected 'time' as the first column label, found '%.*s'",
                     nf ? (int)(f0->e - f0->b > 40 ? 40 : f0->e - f0->b) : 0, nf ? f0->b : "");
  }
  int st = set_labels(R, R->fields, nf, 0, 1, label_line);
  if (st) return st;
  const char *dtype = key_value(t, "DataType");
  if (dtype && strcasecmp(dtype, "Vec3") == 0 && R->opt.format != DATA_FMT_CSV) {
    /* OpenSim 4 Vec3 tables (markers, forces): label L holds "x,y,z"; columns L_x, L_y, L_z */
    size_t nc = t->ncols * 3;
    const char **names = arena_calloc(&t->arena, nc + 1, sizeof *names);
    const char **units = arena_calloc(&t->arena, nc + 1, sizeof *units);
    if (!names || !units) return oom(R);
    for (size_t c = 0; c < nc; c++) {
      char buf[300];
      snprintf(buf, sizeof buf, "%.280s_%c", t->names[c / 3], "xyz"[c % 3]);
      if (!(names[c] = arena_strdup(&t->arena, buf))) return oom(R);
    }
    t->names = names;
    t->units = units;
    t->ncols = nc;
    R->vec3 = 1;
  } else if (dtype && strcasecmp(dtype, "double") != 0) {
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, 0, 0,
                     "DataType=%s is not supported; expected double or Vec3", dtype);
  }
  return read_numeric_rows(R, R->opt.format == DATA_FMT_CSV ? ',' : 0);
}

/* A non-negative integer field, -1 if it is not one (bounded: fields are not NUL-terminated). */
static long field_long(const Field *f) {
  long v = 0;
  if (f->b == f->e) return -1;
  for (const char *p = f->b; p < f->e; p++) {
    if (*p < '0' || *p > '9' || v > 100000000) return -1;
    v = v * 10 + (*p - '0');
  }
  return v;
}

static int parse_trc(Reader *R) {
  DataTable *t = R->t;
  t->header = DATA_HDR_TRC;
  const char *b, *e;
  const char *kb = NULL, *ke = NULL, *vb = NULL, *ve = NULL;
  /* line 1: PathFileType; 2: keys; 3: values; 4: marker names; 5: X1 Y1 Z1 */
  if (!next_line(&R->L, &b, &e))
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, 1, 0, "empty .trc file");
  t->title = arena_strndup(&t->arena, b, (size_t)(rtrim(b, e) - b));
  if (!t->title) return oom(R);
  if (!next_line(&R->L, &kb, &ke) || !next_line(&R->L, &vb, &ve))
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line + 1, 0,
                     "truncated .trc header; expected a line of keys (DataRate ... Units) and their values");
  Field kf[32], vf[32];
  size_t nk = split_fields(kb, rtrim(kb, ke), memchr(kb, '\t', (size_t)(ke - kb)) ? '\t' : 0, kf, 32);
  size_t nv = split_fields(vb, rtrim(vb, ve), memchr(vb, '\t', (size_t)(ve - vb)) ? '\t' : 0, vf, 32);
  double scale = 1.0;
  long nmarkers = -1, nframes = -1;
  for (size_t i = 0; i < nk && i < 32; i++) {
    if (i >= nv) break;
    if (add_key(t, kf[i].b, kf[i].e, vf[i].b, vf[i].e)) return oom(R);
    size_t kl = (size_t)(kf[i].e - kf[i].b), vl = (size_t)(vf[i].e - vf[i].b);
    if (kl == 5 && strncasecmp(kf[i].b, "Units", 5) == 0) {
      if (vl == 2 && strncasecmp(vf[i].b, "mm", 2) == 0) scale = 1e-3;
      else if (vl == 2 && strncasecmp(vf[i].b, "cm", 2) == 0) scale = 1e-2;
      else if (vl == 1 && strncasecmp(vf[i].b, "m", 1) == 0) scale = 1.0;
      else
        return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, 3, vf[i].col,
                         "unknown marker Units '%.*s'; expected mm, cm or m", (int)vl, vf[i].b);
    }
    if (kl == 10 && strncasecmp(kf[i].b, "NumMarkers", 10) == 0) nmarkers = field_long(&vf[i]);
    if (kl == 9 && strncasecmp(kf[i].b, "NumFrames", 9) == 0) nframes = field_long(&vf[i]);
  }
  if (!next_line(&R->L, &b, &e))
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line + 1, 0,
                     "missing marker-name line (Frame# Time name ...)");
  size_t label_line = R->L.line;
  e = rtrim(b, e);
  size_t nf = split_fields(b, e, '\t', NULL, 0);
  if (ensure_fields(R, nf + 1)) return oom(R);
  nf = split_fields(b, e, '\t', R->fields, R->maxfields);
  if (nf < 2 || R->fields[1].e - R->fields[1].b != 4 || strncasecmp(R->fields[1].b, "time", 4) != 0)
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, label_line, 1,
                     "expected 'Frame#<TAB>Time' followed by marker names");
  /* marker names: the non-empty fields after Frame#, Time */
  size_t nm = 0;
  for (size_t i = 2; i < nf; i++) nm += R->fields[i].b != R->fields[i].e;
  if (nmarkers >= 0 && (size_t)nmarkers != nm &&
      add_note(t, "header NumMarkers=%ld but %zu marker names", nmarkers, nm))
    return oom(R);
  t->ncols = 3 * nm;
  t->names = arena_calloc(&t->arena, t->ncols ? t->ncols : 1, sizeof *t->names);
  t->units = arena_calloc(&t->arena, t->ncols ? t->ncols : 1, sizeof *t->units);
  if (!t->names || !t->units) return oom(R);
  size_t c = 0;
  for (size_t i = 2; i < nf; i++) {
    Field *g = &R->fields[i];
    if (g->b == g->e) continue;
    for (int a = 0; a < 3; a++) {
      char buf[300];
      snprintf(buf, sizeof buf, "%.*s_%c", (int)(g->e - g->b > 280 ? 280 : g->e - g->b), g->b,
               "xyz"[a]);
      t->names[c] = arena_strdup(&t->arena, buf);
      if (!t->names[c]) return oom(R);
      t->units[c] = "m";
      c++;
    }
  }
  size_t di, dj;
  int dup = find_duplicate(&t->arena, t->names, t->ncols, &di, &dj);
  if (dup < 0) return oom(R);
  if (dup)
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, label_line, 0, "duplicate marker name '%.*s'",
                     (int)strlen(t->names[di]) - 2, t->names[di]);
  if (!next_line(&R->L, &b, &e)) /* X1 Y1 Z1 line */
    return data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line + 1, 0,
                     "missing coordinate-label line (X1 Y1 Z1 ...)");
  /* data rows: tab separated; empty fields are gaps; missing trailing fields too */
  size_t w = t->ncols + 1;
  double *vals = hl_malloc(w * sizeof(double));
  if (!vals) return oom(R);
  int st = 0;
  double tprev = 0;
  size_t trailing_rows = 0;
  while (next_line(&R->L, &b, &e)) {
    e = rtrim(b, e);
    if (blank(b, e)) {
      R->nblank++;
      continue;
    }
    char sep = memchr(b, '\t', (size_t)(e - b)) ? '\t' : 0;
    size_t n = split_fields(b, e, sep, NULL, 0);
    if (ensure_fields(R, n + 1)) {
      st = oom(R);
      break;
    }
    n = split_fields(b, e, sep, R->fields, R->maxfields);
    if (n < 2) {
      st = data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, 1,
                     "expected a frame number and a time");
      break;
    }
    if (n > w + 1) {
      st = data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, R->fields[w + 1].col,
                     "ragged row: %zu fields, expected at most %zu (Frame#, Time, 3 per marker)",
                     n, w + 1);
      break;
    }
    if (n < w + 1) trailing_rows++;
    for (size_t i = 1; i < w + 1; i++) {
      Field *g = i < n ? &R->fields[i] : NULL;
      if (!g || g->b == g->e) {
        if (i == 1) {
          st = data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, g ? g->col : 1,
                         "missing time value");
          goto out;
        }
        vals[i - 1] = NAN;
        t->ngaps++;
        continue;
      }
      const char *q;
      double v = 0;
      int r = scan_number(g->b, g->e, &q, &v);
      if (r == NUM_NONFINITE && i > 1) {
        vals[i - 1] = NAN;
        t->ngaps++;
        continue;
      }
      if (r != NUM_OK || q != g->e) {
        st = data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, g->col,
                       "malformed number '%.*s' in column '%s'", (int)(g->e - g->b > 40 ? 40 : g->e - g->b),
                       g->b, i == 1 ? "Time" : t->names[i - 2]);
        goto out;
      }
      vals[i - 1] = i == 1 ? v : v * scale;
    }
    if (R->nrows > 0) {
      double dt = vals[0] - tprev;
      if (!(dt > 0)) {
        st = data_fail(R->err, DATA_ERR_FORMAT, R->L.name, R->L.line, R->fields[1].col,
                       "time %.10g does not increase (previous row %.10g)", vals[0], tprev);
        break;
      }
      if (dt < R->dtmin) R->dtmin = dt;
      if (dt > R->dtmax) R->dtmax = dt;
    }
    tprev = vals[0];
    if (push_row(R, vals)) {
      st = oom(R);
      break;
    }
  }
out:
  hl_free(vals);
  if (st) return st;
  if (trailing_rows && add_note(t, "%zu rows lack trailing marker columns (kept as gaps)", trailing_rows))
    return oom(R);
  if (nframes >= 0 && (size_t)nframes != R->nrows &&
      add_note(t, "header NumFrames=%ld but %zu frames read", nframes, R->nrows))
    return oom(R);
  return 0;
}

static DataFormat format_from_name(const char *name) {
  const char *dot = strrchr(name, '.');
  if (!dot) return DATA_FMT_AUTO;
  if (strcasecmp(dot, ".trc") == 0) return DATA_FMT_TRC;
  if (strcasecmp(dot, ".csv") == 0) return DATA_FMT_CSV;
  if (strcasecmp(dot, ".mot") == 0 || strcasecmp(dot, ".sto") == 0) return DATA_FMT_STO;
  return DATA_FMT_AUTO;
}

static DataTable *table_alloc(void) {
  Arena a;
  arena_init(&a);
  DataTable *t = arena_calloc(&a, 1, sizeof *t);
  if (!t) {
    arena_free(&a);
    return NULL;
  }
  t->arena = a;
  t->title = "";
  t->in_degrees = -1;
  return t;
}

DataTable *data_table_free(DataTable *t) {
  if (t) {
    Arena a = t->arena;
    arena_free(&a); /* t itself lives in its arena */
  }
  return NULL;
}

int data_table_parse(const char *name, const char *text, size_t len, const DataReadOptions *opt,
                     DataTable **out, DataError *err) {
  *out = NULL;
  if (!name) name = "<memory>";
  /* a UTF-8 byte-order mark (spreadsheet CSV exports) is not part of the first label */
  if (len >= 3 && (unsigned char)text[0] == 0xEF && (unsigned char)text[1] == 0xBB &&
      (unsigned char)text[2] == 0xBF) {
    text += 3;
    len -= 3;
  }
  /* classic Mac line endings (CR only): parse a copy with LF */
  if (len && !memchr(text, '\n', len) && memchr(text, '\r', len)) {
    char *copy = hl_malloc(len);
    if (!copy) return data_fail(err, DATA_ERR_NOMEM, name, 0, 0, "out of memory");
    for (size_t i = 0; i < len; i++) copy[i] = text[i] == '\r' ? '\n' : text[i];
    int st = data_table_parse(name, copy, len, opt, out, err);
    hl_free(copy);
    if (!st && add_note(*out, "CR-only (classic Mac) line endings")) {
      *out = data_table_free(*out);
      return data_fail(err, DATA_ERR_NOMEM, name, 0, 0, "out of memory");
    }
    return st;
  }
  Reader R;
  memset(&R, 0, sizeof R);
  R.L.name = name;
  R.L.buf = R.L.p = text;
  R.L.end = text + len;
  R.err = err;
  R.dtmin = INFINITY;
  R.dtmax = 0;
  if (opt) R.opt = *opt;
  if (R.opt.format == DATA_FMT_AUTO) R.opt.format = format_from_name(name);
  if (R.opt.format == DATA_FMT_AUTO)
    R.opt.format = (len >= 12 && strncmp(text, "PathFileType", 12) == 0) ? DATA_FMT_TRC : DATA_FMT_STO;
  DataTable *t = table_alloc();
  if (!t) return data_fail(err, DATA_ERR_NOMEM, name, 0, 0, "out of memory");
  R.t = t;
  t->format = R.opt.format;
  t->path = arena_strdup(&t->arena, name);
  int st = !t->path ? oom(&R) : t->format == DATA_FMT_TRC ? parse_trc(&R) : parse_storage(&R);
  if (st) goto fail;
  if (R.nrows == 0) {
    st = data_fail(err, DATA_ERR_FORMAT, name, R.L.line, 0, "no data rows");
    goto fail;
  }
  /* header facts */
  const char *deg = key_value(t, "inDegrees");
  if (deg) t->in_degrees = (strcasecmp(deg, "yes") == 0 || strcasecmp(deg, "true") == 0) ? 1 : 0;
  const char *nr = key_value(t, "nRows");
  if (!nr) nr = key_value(t, "datarows");
  if (nr && strtoul(nr, NULL, 10) != R.nrows &&
      add_note(t, "header says %s rows but %zu were read", nr, R.nrows)) {
    st = oom(&R);
    goto fail;
  }
  const char *nc = key_value(t, "nColumns");
  if (!nc) nc = key_value(t, "datacolumns");
  if (nc && strtoul(nc, NULL, 10) != t->ncols + 1 &&
      add_note(t, "header says %s columns but the labels give %zu (time included)", nc, t->ncols + 1)) {
    st = oom(&R);
    goto fail;
  }
  if (R.L.crlf && add_note(t, "Windows (CRLF) line endings")) {
    st = oom(&R);
    goto fail;
  }
  if (R.nblank && add_note(t, "%zu blank lines skipped", R.nblank)) {
    st = oom(&R);
    goto fail;
  }
  if (R.nrows > 1 && R.dtmax - R.dtmin > 1e-9 * (R.dtmax > 1 ? R.dtmax : 1) &&
      add_note(t, "time step not uniform: %.9g to %.9g s", R.dtmin, R.dtmax)) {
    st = oom(&R);
    goto fail;
  }
  if (t->ngaps && add_note(t, "%zu missing values (gaps) stored as NaN", t->ngaps)) {
    st = oom(&R);
    goto fail;
  }
  /* column-major storage (transposed from .trc rows) with unit conversion */
  size_t n = R.nrows, w = t->ncols + 1;
  t->nrows = n;
  if (R.cols) {
    t->time = R.cols;
    t->data = R.cols + n;
  } else {
    t->time = arena_alloc(&t->arena, n * sizeof(double));
    t->data = arena_alloc(&t->arena, (n * t->ncols > 0 ? n * t->ncols : 1) * sizeof(double));
    if (!t->time || !t->data) {
      st = oom(&R);
      goto fail;
    }
    for (size_t r = 0; r < n; r++) t->time[r] = R.rows[r * w];
    for (size_t c = 0; c < t->ncols; c++) {
      double *col = t->data + c * n;
      const double *src = R.rows + c + 1;
      for (size_t r = 0; r < n; r++) col[r] = src[r * w];
    }
  }
  size_t nconv = 0;
  for (size_t c = 0; c < t->ncols; c++) {
    if (t->format == DATA_FMT_TRC) continue;
    int ang = 0;
    t->units[c] = data_guess_unit(t->names[c], t->in_degrees, &ang);
    if (ang && !R.opt.keep_degrees) {
      double *col = t->data + c * n, scale = M_PI / 180.0;
      for (size_t r = 0; r < n; r++) col[r] *= scale;
      nconv++;
    } else if (ang) {
      t->units[c] = strcmp(t->units[c], "rad") == 0 ? "deg" : strcmp(t->units[c], "rad/s") == 0 ? "deg/s" : "deg/s^2";
    }
  }
  if (nconv && add_note(t, "%zu angle columns converted from degrees to radians", nconv)) {
    st = oom(&R);
    goto fail;
  }
  hl_free(R.rows);
  hl_free(R.fields);
  *out = t;
  return 0;
fail:
  hl_free(R.rows);
  hl_free(R.fields);
  data_table_free(t);
  return st;
}

int data_table_read(const char *path, const DataReadOptions *opt, DataTable **out,
                    DataError *err) {
  *out = NULL;
  int fd = open(path, O_RDONLY);
  if (fd < 0) return data_fail(err, DATA_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
  struct stat sb;
  if (fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode) && sb.st_size > 0) {
    /* map the file: no copy, and the page cache supplies the bytes */
    void *m = mmap(NULL, (size_t)sb.st_size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (m != MAP_FAILED) {
      close(fd);
      int st = data_table_parse(path, m, (size_t)sb.st_size, opt, out, err);
      munmap(m, (size_t)sb.st_size);
      return st;
    }
  }
  /* not a regular file (or mmap refused): read it in pieces */
  size_t cap = 1 << 16, len = 0;
  char *buf = hl_malloc(cap);
  if (!buf) {
    close(fd);
    return data_fail(err, DATA_ERR_NOMEM, path, 0, 0, "out of memory");
  }
  for (;;) {
    if (len == cap) {
      char *nb = hl_realloc(buf, cap * 2);
      if (!nb) {
        hl_free(buf);
        close(fd);
        return data_fail(err, DATA_ERR_NOMEM, path, 0, 0, "out of memory");
      }
      buf = nb;
      cap *= 2;
    }
    ssize_t k = read(fd, buf + len, cap - len);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) {
      hl_free(buf);
      close(fd);
      return data_fail(err, DATA_ERR_IO, path, 0, 0, "read error: %s", strerror(errno));
    }
    if (k == 0) break;
    len += (size_t)k;
  }
  close(fd);
  int st = data_table_parse(path, buf, len, opt, out, err);
  hl_free(buf);
  return st;
}

DataTable *data_table_new(size_t nrows, size_t ncols, const char *const *names,
                          const char *const *units) {
  DataTable *t = table_alloc();
  if (!t) return NULL;
  t->format = DATA_FMT_STO;
  t->header = DATA_HDR_STORAGE;
  t->path = "";
  t->nrows = nrows;
  t->ncols = ncols;
  t->names = arena_calloc(&t->arena, ncols ? ncols : 1, sizeof *t->names);
  t->units = arena_calloc(&t->arena, ncols ? ncols : 1, sizeof *t->units);
  t->time = arena_calloc(&t->arena, nrows ? nrows : 1, sizeof(double));
  t->data = arena_calloc(&t->arena, nrows * ncols > 0 ? nrows * ncols : 1, sizeof(double));
  if (!t->names || !t->units || !t->time || !t->data) return data_table_free(t);
  for (size_t c = 0; c < ncols; c++) {
    t->names[c] = arena_strdup(&t->arena, names[c]);
    t->units[c] = arena_strdup(&t->arena, units && units[c] ? units[c] : "");
    if (!t->names[c] || !t->units[c]) return data_table_free(t);
  }
  return t;
}

long data_table_find(const DataTable *t, const char *name) {
  for (size_t c = 0; c < t->ncols; c++)
    if (strcmp(t->names[c], name) == 0) return (long)c;
  return -1;
}

/* .trc: columns must come in <marker>_x, _y, _z triples (in m); written in mm. */
static int write_trc(const DataTable *t, const char *path, DataError *err) {
  if (t->ncols % 3)
    return data_fail(err, DATA_ERR_ARG, path, 0, 0, "a .trc needs columns in x, y, z triples (%zu columns)", t->ncols);
  for (size_t c = 0; c < t->ncols; c++) {
    size_t l = strlen(t->names[c]);
    if (l < 3 || t->names[c][l - 2] != '_' || t->names[c][l - 1] != "xyz"[c % 3] ||
        strncmp(t->names[c], t->names[c - c % 3], l - 2) != 0)
      return data_fail(err, DATA_ERR_ARG, path, 0, 0, "column '%s': expected <marker>_%c", t->names[c], "xyz"[c % 3]);
  }
  FILE *f = fopen(path, "w");
  if (!f) return data_fail(err, DATA_ERR_IO, path, 0, 0, "cannot create: %s", strerror(errno));
  const char *base = strrchr(path, '/');
  double rate = t->nrows > 1 ? (double)(t->nrows - 1) / (t->time[t->nrows - 1] - t->time[0]) : 0;
  size_t nm = t->ncols / 3;
  fprintf(f, "PathFileType\t4\t(X/Y/Z)\t%s\n", base ? base + 1 : path);
  fprintf(f, "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n");
  fprintf(f, "%.10g\t%.10g\t%zu\t%zu\tmm\t%.10g\t1\t%zu\n", rate, rate, t->nrows, nm, rate, t->nrows);
  fprintf(f, "Frame#\tTime");
  for (size_t m = 0; m < nm; m++) fprintf(f, "\t%.*s\t\t", (int)strlen(t->names[3 * m]) - 2, t->names[3 * m]);
  fprintf(f, "\n\t");
  for (size_t m = 0; m < nm; m++) fprintf(f, "\tX%zu\tY%zu\tZ%zu", m + 1, m + 1, m + 1);
  fprintf(f, "\n\n");
  for (size_t r = 0; r < t->nrows; r++) {
    fprintf(f, "%zu\t%.17g", r + 1, t->time[r]);
    for (size_t c = 0; c < t->ncols; c++) {
      double v = t->data[c * t->nrows + r];
      if (isnan(v)) fputc('\t', f); /* a gap */
      else fprintf(f, "\t%.17g", v * 1000.0);
    }
    fputc('\n', f);
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return data_fail(err, DATA_ERR_IO, path, 0, 0, "write error");
  return 0;
}

int data_table_write(const DataTable *t, const char *path, int in_degrees, DataError *err) {
  if (format_from_name(path) == DATA_FMT_TRC) return write_trc(t, path, err);
  int csv = format_from_name(path) == DATA_FMT_CSV;
  FILE *f = fopen(path, "w");
  if (!f) return data_fail(err, DATA_ERR_IO, path, 0, 0, "cannot create: %s", strerror(errno));
  const char *title = t->title && *t->title ? t->title : "hypoload";
  char sep = csv ? ',' : '\t';
  if (!csv)
    fprintf(f, "%s\nversion=1\nnRows=%zu\nnColumns=%zu\ninDegrees=%s\nendheader\n", title, t->nrows,
            t->ncols + 1, in_degrees ? "yes" : "no");
  fputs("time", f);
  for (size_t c = 0; c < t->ncols; c++) fprintf(f, "%c%s", sep, t->names[c]);
  fputc('\n', f);
  for (size_t r = 0; r < t->nrows; r++) {
    fprintf(f, "%.17g", t->time[r]);
    for (size_t c = 0; c < t->ncols; c++) {
      double v = t->data[c * t->nrows + r];
      const char *u = t->units[c] ? t->units[c] : "";
      if (in_degrees && strncmp(u, "rad", 3) == 0) v *= 180.0 / M_PI;
      fprintf(f, "%c%.17g", sep, v);
    }
    fputc('\n', f);
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return data_fail(err, DATA_ERR_IO, path, 0, 0, "write error");
  return 0;
}
