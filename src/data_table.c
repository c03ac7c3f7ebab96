/* data_table.c: the DataTable (reading a file by format, writing, lookup) and the reader state
 * the Storage (data_storage.c) and TRC (data_trc.c) parsers share. */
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
#include "hypoload/c3d.h"
#include "hypoload/fs.h"

int data_fail(HlError *e, int status, const char *file, size_t line, size_t col,
              const char *fmt, ...) {
  if (!e) return status;
  e->code = status;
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

/* ---- the reader ------------------------------------------------------------------------------ */

int data_reader_oom(DataReader *R) {
  return data_fail(R->err, HL_ERR_NOMEM, R->L.name, 0, 0, "out of memory while reading");
}

int data_table_note(DataTable *t, const char *fmt, ...) {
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

int data_table_key(DataTable *t, const char *kb, const char *ke, const char *vb, const char *ve) {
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

const char *data_key_value(const DataTable *t, const char *key) {
  for (size_t i = 0; i < t->nkeys; i++)
    if (strcasecmp(t->keys[i], key) == 0) return t->values[i];
  return NULL;
}

int data_reader_fields(DataReader *R, size_t n) {
  if (n <= R->maxfields) return 0;
  size_t m = n + 64;
  DataField *f = hl_realloc(R->fields, m * sizeof *f);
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
int data_find_duplicate(Arena *a, const char **names, size_t n, size_t *later, size_t *earlier) {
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

static DataFormat format_from_name(const char *name) {
  const char *dot = strrchr(name, '.');
  if (!dot) return DATA_FMT_AUTO;
  if (strcasecmp(dot, ".trc") == 0) return DATA_FMT_TRC;
  if (strcasecmp(dot, ".csv") == 0) return DATA_FMT_CSV;
  if (strcasecmp(dot, ".mot") == 0 || strcasecmp(dot, ".sto") == 0) return DATA_FMT_STO;
  if (strcasecmp(dot, ".c3d") == 0) return DATA_FMT_C3D;
  return DATA_FMT_AUTO;
}

/* A C3D file's table `part` (the forces with their undefined centres of pressure as 0), the
 * reader's notes added to it; d is freed. */
static int c3d_table(C3dData *d, DataC3dPart part, DataTable **out, HlError *err) {
  DataTable **slot = part == DATA_C3D_FORCES ? &d->forces : part == DATA_C3D_ANALOG ? &d->analog : &d->markers;
  static const char *const what[] = {"no markers", "no force platforms", "no analog channels"};
  int st = HL_OK;
  if (!*slot || !(*slot)->nrows || (part == DATA_C3D_MARKERS && !d->npoints))
    st = data_fail(err, HL_ERR_INPUT, d->path, 0, 0, "this C3D file has %s", what[part]);
  DataTable *t = st ? NULL : *slot;
  if (t) *slot = NULL; /* the table keeps its own arena */
  if (t && part == DATA_C3D_FORCES)
    for (size_t k = 0; k < t->nrows * t->ncols; k++)
      if (isnan(t->data[k])) t->data[k] = 0;
  for (size_t i = 0; t && i < d->nnotes; i++)
    if (data_table_note(t, "%s", d->notes[i])) {
      t = data_table_free(t);
      st = data_fail(err, HL_ERR_NOMEM, d->path, 0, 0, "out of memory");
    }
  data_c3d_free(d);
  *out = t;
  return st;
}

int data_table_read_c3d(const char *path, DataC3dPart part, const char *rotation, DataTable **out, HlError *err) {
  *out = NULL;
  C3dOptions co;
  data_c3d_defaults(&co);
  HlError re;
  if (rotation && data_c3d_rotation(rotation, co.rot, &re)) return data_fail(err, HL_ERR_INPUT, path, 0, 0, "%s", re.msg);
  C3dData *d;
  int st = data_c3d_read(path, &co, &d, err);
  return st ? st : c3d_table(d, part, out, err);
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
                     DataTable **out, HlError *err) {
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
    if (!copy) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    for (size_t i = 0; i < len; i++) copy[i] = text[i] == '\r' ? '\n' : text[i];
    int st = data_table_parse(name, copy, len, opt, out, err);
    hl_free(copy);
    if (!st && data_table_note(*out, "CR-only (classic Mac) line endings")) {
      *out = data_table_free(*out);
      return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    }
    return st;
  }
  DataReader R;
  memset(&R, 0, sizeof R);
  R.L.name = name;
  R.L.buf = R.L.p = text;
  R.L.end = text + len;
  R.err = err;
  R.dtmin = INFINITY;
  R.dtmax = 0;
  if (opt) R.opt = *opt;
  if (R.opt.format == DATA_FMT_AUTO) R.opt.format = format_from_name(name);
  if (R.opt.format == DATA_FMT_C3D) {
    C3dData *d;
    int st = data_c3d_parse(name, (const unsigned char *)text, len, NULL, &d, err);
    return st ? st : c3d_table(d, DATA_C3D_MARKERS, out, err);
  }
  if (R.opt.format == DATA_FMT_AUTO)
    R.opt.format = (len >= 12 && strncmp(text, "PathFileType", 12) == 0) ? DATA_FMT_TRC : DATA_FMT_STO;
  DataTable *t = table_alloc();
  if (!t) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  R.t = t;
  t->format = R.opt.format;
  t->path = arena_strdup(&t->arena, name);
  int st = !t->path ? data_reader_oom(&R) : t->format == DATA_FMT_TRC ? data_trc_parse(&R) : data_storage_parse(&R);
  if (st) goto fail;
  if (R.nrows == 0) {
    st = data_fail(err, HL_ERR_SYNTAX, name, R.L.line, 0, "no data rows");
    goto fail;
  }
  /* header facts */
  const char *deg = data_key_value(t, "inDegrees");
  if (deg) t->in_degrees = (strcasecmp(deg, "yes") == 0 || strcasecmp(deg, "true") == 0) ? 1 : 0;
  const char *nr = data_key_value(t, "nRows");
  if (!nr) nr = data_key_value(t, "datarows");
  if (nr && strtoul(nr, NULL, 10) != R.nrows &&
      data_table_note(t, "header says %s rows but %zu were read", nr, R.nrows)) {
    st = data_reader_oom(&R);
    goto fail;
  }
  const char *nc = data_key_value(t, "nColumns");
  if (!nc) nc = data_key_value(t, "datacolumns");
  if (nc && strtoul(nc, NULL, 10) != t->ncols + 1 &&
      data_table_note(t, "header says %s columns but the labels give %zu (time included)", nc, t->ncols + 1)) {
    st = data_reader_oom(&R);
    goto fail;
  }
  if (R.L.crlf && data_table_note(t, "Windows (CRLF) line endings")) {
    st = data_reader_oom(&R);
    goto fail;
  }
  if (R.nblank && data_table_note(t, "%zu blank lines skipped", R.nblank)) {
    st = data_reader_oom(&R);
    goto fail;
  }
  if (R.nrows > 1 && R.dtmax - R.dtmin > 1e-9 * (R.dtmax > 1 ? R.dtmax : 1) &&
      data_table_note(t, "time step not uniform: %.9g to %.9g s", R.dtmin, R.dtmax)) {
    st = data_reader_oom(&R);
    goto fail;
  }
  if (t->ngaps && data_table_note(t, "%zu missing values (gaps) stored as NaN", t->ngaps)) {
    st = data_reader_oom(&R);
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
      st = data_reader_oom(&R);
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
  if (nconv && data_table_note(t, "%zu angle columns converted from degrees to radians", nconv)) {
    st = data_reader_oom(&R);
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
                    HlError *err) {
  *out = NULL;
  HlError fe;
  /* a device, FIFO or directory is refused before it is opened (a FIFO's open would block) */
  if ((opt && opt->format == DATA_FMT_C3D) || ((!opt || opt->format == DATA_FMT_AUTO) && format_from_name(path) == DATA_FMT_C3D))
    return data_table_read_c3d(path, DATA_C3D_MARKERS, NULL, out, err);
  int cst = fs_check_input(path, FS_MAX_TABLE_BYTES, &fe);
  if (cst != HL_OK && cst != HL_ERR_IO) return data_fail(err, cst, path, 0, 0, "%s", fe.msg);
  int fd = open(path, O_RDONLY | O_NONBLOCK);
  if (fd < 0) return data_fail(err, HL_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
  struct stat sb;
  if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) { /* replaced since the check */
    close(fd);
    return data_fail(err, HL_ERR_INPUT, path, 0, 0, "not a regular file");
  }
  if (sb.st_size > 0) {
    /* map the file: no copy, and the page cache supplies the bytes */
    void *m = mmap(NULL, (size_t)sb.st_size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (m != MAP_FAILED) {
      close(fd);
      int st = data_table_parse(path, m, (size_t)sb.st_size, opt, out, err);
      munmap(m, (size_t)sb.st_size);
      return st;
    }
  }
  /* empty, or mmap refused: read it in pieces */
  size_t cap = 1 << 16, len = 0;
  char *buf = hl_malloc(cap);
  if (!buf) {
    close(fd);
    return data_fail(err, HL_ERR_NOMEM, path, 0, 0, "out of memory");
  }
  for (;;) {
    if (len == cap) {
      char *nb = hl_realloc(buf, cap * 2);
      if (!nb) {
        hl_free(buf);
        close(fd);
        return data_fail(err, HL_ERR_NOMEM, path, 0, 0, "out of memory");
      }
      buf = nb;
      cap *= 2;
    }
    ssize_t k = read(fd, buf + len, cap - len);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) {
      hl_free(buf);
      close(fd);
      return data_fail(err, HL_ERR_IO, path, 0, 0, "read error: %s", strerror(errno));
    }
    if (k == 0) break;
    len += (size_t)k;
    if (len > FS_MAX_TABLE_BYTES) { /* grew past the cap while being read */
      hl_free(buf);
      close(fd);
      return data_fail(err, HL_ERR_LIMIT, path, 0, 0, "larger than the %zu MiB limit for this kind of file",
                       FS_MAX_TABLE_BYTES >> 20);
    }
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

int data_table_write(const DataTable *t, const char *path, int in_degrees, HlError *err) {
  DataFormat f = format_from_name(path);
  if (f == DATA_FMT_TRC) return data_trc_write(t, path, err);
  return data_storage_write(t, path, in_degrees, f == DATA_FMT_CSV, err);
}
