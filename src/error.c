/* error.c: the one error value (HlError): setters, names of the codes, and the rendering that
 * quotes a study's line with a caret, as the language's diagnostics do. */
#include "hypoload/error.h"
#include "hypoload/utf8.h"

#include <stdio.h>
#include <string.h>

const char *hl_status_name(int code) {
  switch (code) {
#define HL_STATUS_NAME(name, value, msg) \
  case value: return #name;
    HL_STATUS_LIST(HL_STATUS_NAME)
#undef HL_STATUS_NAME
  }
  return "HL_UNKNOWN";
}

const char *hl_status_message(int code) {
  switch (code) {
#define HL_STATUS_MSG(name, value, msg) \
  case value: return msg;
    HL_STATUS_LIST(HL_STATUS_MSG)
#undef HL_STATUS_MSG
  }
  return code < 0 ? "failure" : "information";
}

static void set_place(HlError *e, HlLoc loc) {
  e->file[0] = '\0';
  e->line = e->col = 0;
  if (!loc.file || !loc.file[0]) return;
  snprintf(e->file, sizeof e->file, "%s", loc.file);
  if (loc.line > 0) {
    e->line = loc.line;
    e->col = loc.col > 0 ? loc.col : 0;
  }
}

int hl_verror(HlError *e, int code, const char *fmt, va_list ap) {
  if (!e) return code;
  e->code = code;
  e->file[0] = '\0';
  e->line = e->col = 0;
  vsnprintf(e->msg, sizeof e->msg, fmt, ap);
  return code;
}

int hl_error(HlError *e, int code, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  hl_verror(e, code, fmt, ap);
  va_end(ap);
  return code;
}

int hl_error_at(HlError *e, int code, HlLoc loc, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  hl_verror(e, code, fmt, ap);
  va_end(ap);
  if (e) set_place(e, loc);
  return code;
}

int hl_error_prefix(HlError *e, const char *fmt, ...) {
  if (!e) return HL_OK;
  char head[HL_ERROR_MSG_MAX], old[HL_ERROR_MSG_MAX];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(head, sizeof head, fmt, ap);
  va_end(ap);
  memcpy(old, e->msg, sizeof old);
  size_t h = strlen(head), k = strlen(old);
  if (h > sizeof e->msg - 1) h = sizeof e->msg - 1;
  if (k > sizeof e->msg - 1 - h) k = sizeof e->msg - 1 - h;
  memcpy(e->msg, head, h);
  memcpy(e->msg + h, old, k);
  e->msg[h + k] = '\0';
  return e->code;
}

void hl_error_locate(HlError *e, HlLoc loc) {
  if (e && !e->file[0]) set_place(e, loc);
}

void hl_error_clear(HlError *e) {
  if (!e) return;
  e->code = HL_OK;
  e->file[0] = '\0';
  e->line = e->col = 0;
  e->msg[0] = '\0';
}

/* ---- rendering ----------------------------------------------------------------------------- */

typedef struct {
  char *p;
  size_t n, cap; /* used, size of p (cap 0: measure only) */
} Out;

static void put(Out *o, const char *s, size_t k) {
  if (o->cap > 0 && o->n < o->cap - 1) {
    size_t room = o->cap - 1 - o->n;
    memcpy(o->p + o->n, s, k < room ? k : room);
    o->p[o->n + (k < room ? k : room)] = '\0';
  }
  o->n += k;
}

enum { WINDOW = 160, LEAD = 60 }; /* characters shown of a long line; before the column */

/* The quote with the caret at byte offset off of the line (past its end: after it). */
static void quote_at(Out *o, const char *line, size_t len, size_t off, int width) {
  const unsigned char *t = (const unsigned char *)line;
  if (len > 0 && t[len - 1] == '\r') len--;
  size_t ws = 0, we = len;
  int cut_left = 0, cut_right = 0;
  if (len > WINDOW) {
    if (off > LEAD) {
      ws = off - LEAD;
      while (ws < len && (t[ws] & 0xC0) == 0x80) ws++; /* start on a character */
      cut_left = 1;
    }
    if (we - ws > WINDOW) {
      we = ws + WINDOW;
      while (we > ws && (t[we] & 0xC0) == 0x80) we--;
      cut_right = 1;
    }
  }
  char pad[WINDOW + 8];
  size_t np = 0;
  put(o, "    ", 4);
  if (cut_left) {
    put(o, "...", 3);
    memcpy(pad, "   ", 3);
    np = 3;
  }
  for (size_t i = ws; i < we;) {
    size_t k = utf8_decode(t + i, we - i, NULL);
    int before = i < off;
    if (k == 0 || t[i] == 0 || (t[i] < 0x20 && t[i] != '\t') || t[i] == 0x7f) {
      put(o, "?", 1);
      k = 1;
      if (before && np < sizeof pad) pad[np++] = ' ';
    } else {
      put(o, line + i, k);
      if (before && np < sizeof pad) pad[np++] = t[i] == '\t' ? '\t' : ' ';
    }
    i += k;
  }
  if (cut_right) put(o, "...", 3);
  put(o, "\n    ", 5);
  put(o, pad, np);
  put(o, "^", 1);
  /* the underline stops where the shown text does */
  int shown = 0;
  for (size_t i = off; i < we; i++)
    if ((t[i] & 0xC0) != 0x80) shown++;
  if (width > shown) width = shown;
  for (int i = 1; i < width; i++) put(o, "~", 1);
  put(o, "\n", 1);
}

/* The quote with the caret at column col (UTF-8 code points, an invalid byte counting as one). */
static void quote(Out *o, const char *line, size_t len, int col, int width) {
  const unsigned char *t = (const unsigned char *)line;
  size_t off = 0, end = len > 0 && t[len - 1] == '\r' ? len - 1 : len;
  for (int c = 1; c < col && off < end; c++) {
    size_t k = utf8_decode(t + off, end - off, NULL);
    off += k ? k : 1;
  }
  quote_at(o, line, len, off, width);
}

size_t hl_error_quote(char *buf, size_t n, const char *line, size_t len, int col, int width) {
  Out o = {buf, buf && n ? strlen(buf) : 0, buf ? n : 0};
  if (o.cap && o.n >= o.cap) o.n = o.cap - 1;
  quote(&o, line, len, col, width);
  return o.n;
}

size_t hl_error_quote_at(char *buf, size_t n, const char *line, size_t len, size_t off, int width) {
  Out o = {buf, buf && n ? strlen(buf) : 0, buf ? n : 0};
  if (o.cap && o.n >= o.cap) o.n = o.cap - 1;
  quote_at(&o, line, len, off, width);
  return o.n;
}

enum { LINE_MAX_READ = 16384 }; /* bytes of a quoted line read at most */

/* Reads line `line` (1-based) of path into buf; returns its length or -1. */
static long read_line(const char *path, int line, char *buf, size_t n) {
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  int cur = 1, ch;
  long k = -1;
  while (cur < line && (ch = getc(f)) != EOF)
    if (ch == '\n') cur++;
  if (cur == line) {
    k = 0;
    while ((ch = getc(f)) != EOF && ch != '\n')
      if ((size_t)k < n) buf[k++] = (char)ch;
  }
  fclose(f);
  return k;
}

size_t hl_error_format(const HlError *e, char *buf, size_t n) {
  Out o = {buf, 0, buf ? n : 0};
  if (buf && n) buf[0] = '\0';
  if (!e) return 0;
  char head[HL_ERROR_FILE_MAX + HL_ERROR_MSG_MAX + 64];
  int hn;
  if (e->file[0] && e->line > 0 && e->col > 0)
    hn = snprintf(head, sizeof head, "%s:%d:%d: error: %s\n", e->file, e->line, e->col, e->msg);
  else if (e->file[0] && e->line > 0)
    hn = snprintf(head, sizeof head, "%s:%d: error: %s\n", e->file, e->line, e->msg);
  else if (e->file[0])
    hn = snprintf(head, sizeof head, "%s: error: %s\n", e->file, e->msg);
  else
    hn = snprintf(head, sizeof head, "error: %s\n", e->msg);
  if (hn > 0) put(&o, head, (size_t)hn < sizeof head ? (size_t)hn : sizeof head - 1);
  if (e->file[0] && e->line > 0 && e->col > 0) {
    char line[LINE_MAX_READ];
    long k = read_line(e->file, e->line, line, sizeof line);
    if (k >= 0) quote(&o, line, (size_t)k, e->col, 1);
  }
  return o.n;
}
