/* data_trc.c: marker trajectories in the .trc format: reading and writing (mm in the file, m in
 * the table). */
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

static int push_row(DataReader *R, const double *vals) {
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

/* A non-negative integer field, -1 if it is not one (bounded: fields are not NUL-terminated). */
static long field_long(const DataField *f) {
  long v = 0;
  if (f->b == f->e) return -1;
  for (const char *p = f->b; p < f->e; p++) {
    if (*p < '0' || *p > '9' || v > 100000000) return -1;
    v = v * 10 + (*p - '0');
  }
  return v;
}

int data_trc_parse(DataReader *R) {
  DataTable *t = R->t;
  t->header = DATA_HDR_TRC;
  const char *b, *e;
  const char *kb = NULL, *ke = NULL, *vb = NULL, *ve = NULL;
  /* line 1: PathFileType; 2: keys; 3: values; 4: marker names; 5: X1 Y1 Z1 */
  if (!data_next_line(&R->L, &b, &e))
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, 1, 0, "empty .trc file");
  t->title = arena_strndup(&t->arena, b, (size_t)(data_rtrim(b, e) - b));
  if (!t->title) return data_reader_oom(R);
  if (!data_next_line(&R->L, &kb, &ke) || !data_next_line(&R->L, &vb, &ve))
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line + 1, 0,
                     "truncated .trc header; expected a line of keys (DataRate ... Units) and their values");
  DataField kf[32], vf[32];
  size_t nk = data_split_fields(kb, data_rtrim(kb, ke), memchr(kb, '\t', (size_t)(ke - kb)) ? '\t' : 0, kf, 32);
  size_t nv = data_split_fields(vb, data_rtrim(vb, ve), memchr(vb, '\t', (size_t)(ve - vb)) ? '\t' : 0, vf, 32);
  double scale = 1.0;
  long nmarkers = -1, nframes = -1;
  for (size_t i = 0; i < nk && i < 32; i++) {
    if (i >= nv) break;
    if (data_table_key(t, kf[i].b, kf[i].e, vf[i].b, vf[i].e)) return data_reader_oom(R);
    size_t kl = (size_t)(kf[i].e - kf[i].b), vl = (size_t)(vf[i].e - vf[i].b);
    if (kl == 5 && strncasecmp(kf[i].b, "Units", 5) == 0) {
      if (vl == 2 && strncasecmp(vf[i].b, "mm", 2) == 0) scale = 1e-3;
      else if (vl == 2 && strncasecmp(vf[i].b, "cm", 2) == 0) scale = 1e-2;
      else if (vl == 1 && strncasecmp(vf[i].b, "m", 1) == 0) scale = 1.0;
      else
        return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, 3, vf[i].col,
                         "unknown marker Units '%.*s'; expected mm, cm or m", (int)vl, vf[i].b);
    }
    if (kl == 10 && strncasecmp(kf[i].b, "NumMarkers", 10) == 0) nmarkers = field_long(&vf[i]);
    if (kl == 9 && strncasecmp(kf[i].b, "NumFrames", 9) == 0) nframes = field_long(&vf[i]);
  }
  if (!data_next_line(&R->L, &b, &e))
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line + 1, 0,
                     "missing marker-name line (Frame# Time name ...)");
  size_t label_line = R->L.line;
  e = data_rtrim(b, e);
  size_t nf = data_split_fields(b, e, '\t', NULL, 0);
  if (data_reader_fields(R, nf + 1)) return data_reader_oom(R);
  nf = data_split_fields(b, e, '\t', R->fields, R->maxfields);
  if (nf < 2 || R->fields[1].e - R->fields[1].b != 4 || strncasecmp(R->fields[1].b, "time", 4) != 0)
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, label_line, 1,
                     "expected 'Frame#<TAB>Time' followed by marker names");
  /* marker names: the non-empty fields after Frame#, Time */
  size_t nm = 0;
  for (size_t i = 2; i < nf; i++) nm += R->fields[i].b != R->fields[i].e;
  if (nmarkers >= 0 && (size_t)nmarkers != nm &&
      data_table_note(t, "header NumMarkers=%ld but %zu marker names", nmarkers, nm))
    return data_reader_oom(R);
  t->ncols = 3 * nm;
  t->names = arena_calloc(&t->arena, t->ncols ? t->ncols : 1, sizeof *t->names);
  t->units = arena_calloc(&t->arena, t->ncols ? t->ncols : 1, sizeof *t->units);
  if (!t->names || !t->units) return data_reader_oom(R);
  size_t c = 0;
  for (size_t i = 2; i < nf; i++) {
    DataField *g = &R->fields[i];
    if (g->b == g->e) continue;
    for (int a = 0; a < 3; a++) {
      char buf[300];
      snprintf(buf, sizeof buf, "%.*s_%c", (int)(g->e - g->b > 280 ? 280 : g->e - g->b), g->b,
               "xyz"[a]);
      t->names[c] = arena_strdup(&t->arena, buf);
      if (!t->names[c]) return data_reader_oom(R);
      t->units[c] = "m";
      c++;
    }
  }
  size_t di, dj;
  int dup = data_find_duplicate(&t->arena, t->names, t->ncols, &di, &dj);
  if (dup < 0) return data_reader_oom(R);
  if (dup)
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, label_line, 0, "duplicate marker name '%.*s'",
                     (int)strlen(t->names[di]) - 2, t->names[di]);
  if (!data_next_line(&R->L, &b, &e)) /* X1 Y1 Z1 line */
    return data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line + 1, 0,
                     "missing coordinate-label line (X1 Y1 Z1 ...)");
  /* data rows: tab separated; empty fields are gaps; missing trailing fields too */
  size_t w = t->ncols + 1;
  double *vals = hl_malloc(w * sizeof(double));
  if (!vals) return data_reader_oom(R);
  int st = 0;
  double tprev = 0;
  size_t trailing_rows = 0;
  while (data_next_line(&R->L, &b, &e)) {
    e = data_rtrim(b, e);
    if (data_blank(b, e)) {
      R->nblank++;
      continue;
    }
    char sep = memchr(b, '\t', (size_t)(e - b)) ? '\t' : 0;
    size_t n = data_split_fields(b, e, sep, NULL, 0);
    if (data_reader_fields(R, n + 1)) {
      st = data_reader_oom(R);
      break;
    }
    n = data_split_fields(b, e, sep, R->fields, R->maxfields);
    if (n < 2) {
      st = data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, 1,
                     "expected a frame number and a time");
      break;
    }
    if (n > w + 1) {
      st = data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, R->fields[w + 1].col,
                     "ragged row: %zu fields, expected at most %zu (Frame#, Time, 3 per marker)",
                     n, w + 1);
      break;
    }
    if (n < w + 1) trailing_rows++;
    for (size_t i = 1; i < w + 1; i++) {
      DataField *g = i < n ? &R->fields[i] : NULL;
      if (!g || g->b == g->e) {
        if (i == 1) {
          st = data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, g ? g->col : 1,
                         "missing time value");
          goto out;
        }
        vals[i - 1] = NAN;
        t->ngaps++;
        continue;
      }
      const char *q;
      double v = 0;
      int r = data_scan_number(g->b, g->e, &q, &v);
      if (r == NUM_NONFINITE && i > 1) {
        vals[i - 1] = NAN;
        t->ngaps++;
        continue;
      }
      if (r != NUM_OK || q != g->e) {
        st = data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, g->col,
                       "malformed number '%.*s' in column '%s'", (int)(g->e - g->b > 40 ? 40 : g->e - g->b),
                       g->b, i == 1 ? "Time" : t->names[i - 2]);
        goto out;
      }
      vals[i - 1] = i == 1 ? v : v * scale;
    }
    if (R->nrows > 0) {
      double dt = vals[0] - tprev;
      if (!(dt > 0)) {
        st = data_fail(R->err, HL_ERR_SYNTAX, R->L.name, R->L.line, R->fields[1].col,
                       "time %.10g does not increase (previous row %.10g)", vals[0], tprev);
        break;
      }
      if (dt < R->dtmin) R->dtmin = dt;
      if (dt > R->dtmax) R->dtmax = dt;
    }
    tprev = vals[0];
    if (push_row(R, vals)) {
      st = data_reader_oom(R);
      break;
    }
  }
out:
  hl_free(vals);
  if (st) return st;
  if (trailing_rows && data_table_note(t, "%zu rows lack trailing marker columns (kept as gaps)", trailing_rows))
    return data_reader_oom(R);
  if (nframes >= 0 && (size_t)nframes != R->nrows &&
      data_table_note(t, "header NumFrames=%ld but %zu frames read", nframes, R->nrows))
    return data_reader_oom(R);
  return 0;
}


/* .trc: columns must come in <marker>_x, _y, _z triples (in m); written in mm. */
int data_trc_write(const DataTable *t, const char *path, HlError *err) {
  if (t->ncols % 3)
    return data_fail(err, HL_ERR_INPUT, path, 0, 0, "a .trc needs columns in x, y, z triples (%zu columns)", t->ncols);
  for (size_t c = 0; c < t->ncols; c++) {
    size_t l = strlen(t->names[c]);
    if (l < 3 || t->names[c][l - 2] != '_' || t->names[c][l - 1] != "xyz"[c % 3] ||
        strncmp(t->names[c], t->names[c - c % 3], l - 2) != 0)
      return data_fail(err, HL_ERR_INPUT, path, 0, 0, "column '%s': expected <marker>_%c", t->names[c], "xyz"[c % 3]);
  }
  FILE *f = fopen(path, "w");
  if (!f) return data_fail(err, HL_ERR_IO, path, 0, 0, "cannot create: %s", strerror(errno));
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
  int dg = t->digits > 0 && t->digits < 17 ? t->digits : 17;
  for (size_t r = 0; r < t->nrows; r++) {
    fprintf(f, "%zu\t%.17g", r + 1, t->time[r]);
    for (size_t c = 0; c < t->ncols; c++) {
      double v = t->data[c * t->nrows + r];
      if (isnan(v)) fputc('\t', f); /* a gap */
      else fprintf(f, "\t%.*g", dg, v * 1000.0);
    }
    fputc('\n', f);
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return data_fail(err, HL_ERR_IO, path, 0, 0, "write error");
  return 0;
}
