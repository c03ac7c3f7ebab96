/* adapt_sto.c: a minimal reader of OpenSim .sto/.mot column data for `hypoload adapt`.
 *
 * Stand-in until the data module's table reader lands (branch `data`); only adapt_cli.c uses
 * it, through adapt_table_read in adapt_impl.h, so replacing it touches one call.
 * Format: optional header lines ending with a line "endheader"; then a line of column labels
 * and rows of numbers, separated by tabs or spaces. Without "endheader" the first line is the
 * label line. Blank lines are skipped. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "adapt_impl.h"
#include "hypoload/arena.h"

#define MAX_FILE_BYTES (512L << 20)

static int is_sep(char c) { return c == ' ' || c == '\t' || c == '\r' || c == ','; }

/* Splits line [s, e) into tokens in place (NUL-terminated); returns the count (<= max). */
static size_t split(char *s, char *e, char **tok, size_t max) {
  size_t n = 0;
  while (s < e) {
    while (s < e && is_sep(*s)) s++;
    if (s >= e) break;
    char *b = s;
    while (s < e && !is_sep(*s)) s++;
    *s = '\0';
    if (n < max) tok[n] = b;
    n++;
    s++;
  }
  return n;
}

static size_t count_tokens(const char *s, const char *e) {
  size_t n = 0;
  for (int in = 0; s < e; s++) {
    if (is_sep(*s)) in = 0;
    else if (!in) in = 1, n++;
  }
  return n;
}

static int blank(const char *s, const char *e) {
  for (; s < e; s++)
    if (!is_sep(*s)) return 0;
  return 1;
}

static int read_all(const char *path, char **buf, size_t *len, char *msg, size_t msg_size) {
  FILE *f = fopen(path, "rb");
  if (!f) return adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s: cannot open: %s", path, strerror(errno));
  size_t cap = 1 << 16, n = 0;
  char *b = hl_malloc(cap + 1);
  int st = ADAPT_OK;
  while (b) {
    size_t got = fread(b + n, 1, cap - n, f);
    n += got;
    if (n < cap) break;
    if ((long)cap >= MAX_FILE_BYTES) {
      st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s: larger than %ld MiB", path, MAX_FILE_BYTES >> 20);
      break;
    }
    char *nb = hl_realloc(b, 2 * cap + 1);
    if (!nb) {
      hl_free(b);
      b = NULL;
      break;
    }
    b = nb;
    cap *= 2;
  }
  if (!b && st == ADAPT_OK) st = adapt_fail(ADAPT_NO_MEMORY, msg, msg_size, "%s: out of memory", path);
  if (st == ADAPT_OK && ferror(f)) st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s: read error", path);
  fclose(f);
  if (st != ADAPT_OK) {
    hl_free(b);
    return st;
  }
  b[n] = '\0';
  *buf = b;
  *len = n;
  return ADAPT_OK;
}

int adapt_table_read(const char *path, Arena *a, AdaptTable *t, char *msg, size_t msg_size) {
  memset(t, 0, sizeof *t);
  char *buf = NULL;
  size_t len = 0;
  int st = read_all(path, &buf, &len, msg, msg_size);
  if (st != ADAPT_OK) return st;
  if (memchr(buf, '\0', len)) {
    hl_free(buf);
    return adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s: not a text file (contains NUL bytes)", path);
  }
  int has_endheader = 0;
  for (char *s = buf; (s = strstr(s, "endheader")); s += 9) {
    int at_line_start = s == buf || s[-1] == '\n';
    char *e = s + 9;
    while (*e == ' ' || *e == '\t' || *e == '\r') e++;
    if (at_line_start && (*e == '\n' || *e == '\0')) {
      has_endheader = 1;
      break;
    }
  }
  size_t cap_rows = 0;
  int in_header = has_endheader;
  long line = 0;
  char **tok = NULL;
  size_t tok_cap = 0;
  st = ADAPT_OK;
  for (char *s = buf; s < buf + len && st == ADAPT_OK;) {
    char *e = memchr(s, '\n', (size_t)(buf + len - s));
    if (!e) e = buf + len;
    line++;
    char *next = e + 1;
    if (in_header) {
      if (!strncmp(s, "endheader", 9) && blank(s + 9, e)) in_header = 0;
      s = next;
      continue;
    }
    if (blank(s, e)) {
      s = next;
      continue;
    }
    if (!t->names) { /* label line */
      size_t n = count_tokens(s, e);
      char *copy = arena_strndup(a, s, (size_t)(e - s));
      t->names = arena_calloc(a, n ? n : 1, sizeof *t->names);
      if (!copy || !t->names) {
        st = adapt_fail(ADAPT_NO_MEMORY, msg, msg_size, "%s: out of memory", path);
        break;
      }
      t->n_cols = split(copy, copy + strlen(copy), t->names, n);
      if (t->n_cols < 2) {
        st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size,
                        "%s:%ld: expected column labels (time and at least one data column)", path, line);
        break;
      }
      tok_cap = t->n_cols + 1;
      tok = hl_malloc(tok_cap * sizeof *tok);
      if (!tok) st = adapt_fail(ADAPT_NO_MEMORY, msg, msg_size, "%s: out of memory", path);
      s = next;
      continue;
    }
    size_t n = split(s, e, tok, tok_cap);
    if (n != t->n_cols) {
      st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s:%ld: expected %zu values (one per column label), found %zu",
                      path, line, t->n_cols, n);
      break;
    }
    if (t->n_rows == cap_rows) {
      size_t nc = cap_rows ? 2 * cap_rows : 256;
      double *nd = hl_realloc(t->data, nc * t->n_cols * sizeof *nd);
      if (!nd) {
        st = adapt_fail(ADAPT_NO_MEMORY, msg, msg_size, "%s: out of memory", path);
        break;
      }
      t->data = nd;
      cap_rows = nc;
    }
    for (size_t j = 0; j < n; j++) {
      char *end;
      errno = 0;
      double v = strtod(tok[j], &end);
      if (end == tok[j] || *end != '\0' || errno == ERANGE) {
        st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s:%ld: column '%s': expected a number, found '%s'", path,
                        line, t->names[j], tok[j]);
        break;
      }
      t->data[t->n_rows * t->n_cols + j] = v;
    }
    t->n_rows++;
    s = next;
  }
  hl_free(tok);
  hl_free(buf);
  if (st == ADAPT_OK && !t->names)
    st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s: no column labels%s", path,
                    has_endheader ? " after 'endheader'" : "");
  if (st == ADAPT_OK && t->n_rows == 0) st = adapt_fail(ADAPT_BAD_INPUT, msg, msg_size, "%s: no data rows", path);
  if (st != ADAPT_OK) adapt_table_free(t);
  return st;
}

void adapt_table_free(AdaptTable *t) {
  hl_free(t->data);
  t->data = NULL;
  t->n_rows = 0;
}

long adapt_table_column(const AdaptTable *t, const char *name) {
  for (size_t j = 0; j < t->n_cols; j++)
    if (!strcmp(t->names[j], name)) return (long)j;
  return -1;
}
