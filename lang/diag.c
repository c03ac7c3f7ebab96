/* diag.c: diagnostics — "file:line:col: error: message" (or "warning: ..."), the quoted line and
 * a ^ underline, handed to the caller's sink (library code never prints). Also the name interner. */
#include <stdio.h>
#include <string.h>

#include "lang_impl.h"

void diag_init(Diag *d, Arena *a, const LangOptions *opt) {
  memset(d, 0, sizeof *d);
  d->arena = a;
  d->sink = opt ? opt->sink : NULL;
  d->ud = opt ? opt->sink_ud : NULL;
  d->max_errors = opt && opt->max_errors > 0 ? opt->max_errors : 20;
}

static bool build_lines(SrcFile *f) {
  if (f->lines) return true;
  size_t n = 1;
  for (size_t i = 0; i < f->len; i++)
    if (f->text[i] == '\n') n++;
  uint32_t *l = arena_alloc(f->arena, n * sizeof *l);
  if (!l) return false;
  size_t k = 0;
  l[k++] = 0;
  for (size_t i = 0; i < f->len; i++)
    if (f->text[i] == '\n') l[k++] = (uint32_t)(i + 1);
  f->lines = l;
  f->nlines = n;
  return true;
}

/* line index (0-based) containing byte offset off */
static size_t line_of(const SrcFile *f, uint32_t off) {
  size_t lo = 0, hi = f->nlines;
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (f->lines[mid] <= off) lo = mid; else hi = mid;
  }
  return lo;
}

static int count_chars(const char *s, size_t n) {
  int c = 0;
  for (size_t i = 0; i < n; i++)
    if (((unsigned char)s[i] & 0xC0) != 0x80) c++;
  return c;
}

void diag_loc(Span sp, int *line, int *col) {
  *line = 0;
  *col = 0;
  SrcFile *f = (SrcFile *)sp.file;
  if (!f || !build_lines(f)) return;
  uint32_t off = sp.start > f->len ? (uint32_t)f->len : sp.start;
  size_t li = line_of(f, off);
  *line = (int)li + 1;
  *col = count_chars(f->text + f->lines[li], off - f->lines[li]) + 1;
}

HlLoc diag_hlloc(Span sp) {
  HlLoc l = {sp.file ? sp.file->path : "", 0, 0};
  diag_loc(sp, &l.line, &l.col);
  return l;
}

typedef struct {
  char *p;
  size_t n, cap;
} Buf;

static void put(Buf *b, const char *s, size_t n) {
  if (b->n + n + 1 > b->cap) n = b->cap - b->n - 1;
  memcpy(b->p + b->n, s, n);
  b->n += n;
  b->p[b->n] = '\0';
}

/* The span's line quoted with the span underlined (hl_error_quote_at renders it). */
static void render_source(Buf *b, const SrcFile *f, Span sp) {
  if (!f || !f->lines) return;
  uint32_t off = sp.start > f->len ? (uint32_t)f->len : sp.start;
  size_t li = line_of(f, off);
  uint32_t ls = f->lines[li];
  uint32_t le = li + 1 < f->nlines ? f->lines[li + 1] - 1 : (uint32_t)f->len;
  uint32_t ue = sp.end > le ? le : sp.end;
  int width = ue > off ? count_chars(f->text + off, ue - off) : 0;
  b->n = hl_error_quote_at(b->p, b->cap, f->text + ls, le - ls, off - ls, width);
}

/* Renders msg at sp ("file:line:col: LEVEL: msg", the quoted line and the caret) for the sink. */
static void emit(Diag *d, LangDiagLevel level, Span sp, const char *msg) {
  if (!d->sink) return;
  static const char *const words[] = {"error", "warning", "note"};
  LangDiag ld = {level, sp.file ? sp.file->path : "", 0, 0, msg, NULL};
  diag_loc(sp, &ld.line, &ld.col);
  char out[2048];
  Buf b = {out, 0, sizeof out};
  out[0] = '\0';
  char head[700];
  int hn;
  /* the "too many errors" line is a note, shown as an error line without a place */
  const char *w = level == LANG_DIAG_WARNING ? words[1] : words[0];
  if (ld.line > 0)
    hn = snprintf(head, sizeof head, "%s:%d:%d: %s: %s\n", ld.file, ld.line, ld.col, w, msg);
  else if (sp.file)
    hn = snprintf(head, sizeof head, "%s: %s: %s\n", ld.file, w, msg);
  else
    hn = snprintf(head, sizeof head, "%s: %s\n", w, msg);
  put(&b, head, hn < 0 ? 0 : (size_t)hn >= sizeof head ? sizeof head - 1 : (size_t)hn);
  if (ld.line > 0) render_source(&b, sp.file, sp);
  ld.rendered = out;
  d->sink(&ld, d->ud);
}

bool diag_verror(Diag *d, Span sp, const char *fmt, va_list ap) {
  if (d->stopped) return false;
  d->nerrors++;
  char msg[512];
  vsnprintf(msg, sizeof msg, fmt, ap);
  if (d->nerrors > d->max_errors) {
    d->stopped = true;
    snprintf(msg, sizeof msg, "too many errors (limit %d); stopping", d->max_errors);
    sp.file = NULL;
    d->nerrors--;
  }
  /* the "too many errors" line is a note: it is not counted as one more error */
  emit(d, d->stopped ? LANG_DIAG_NOTE : LANG_DIAG_ERROR, sp, msg);
  return false;
}

void diag_vwarning(Diag *d, Span sp, const char *fmt, va_list ap) {
  if (d->stopped) return;
  char msg[512];
  vsnprintf(msg, sizeof msg, fmt, ap);
  emit(d, LANG_DIAG_WARNING, sp, msg);
}

bool diag_error(Diag *d, Span sp, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  diag_verror(d, sp, fmt, ap);
  va_end(ap);
  return false;
}

bool diag_oom(Diag *d) {
  if (d->oom) return false;
  d->oom = true;
  Span none = {NULL, 0, 0};
  bool was = d->stopped;
  d->stopped = false;
  diag_error(d, none, "out of memory");
  d->stopped = was;
  return false;
}

/* ---- interner ---------------------------------------------------------------------------- */
static uint32_t hash_bytes(const char *s, size_t n) {
  uint32_t h = 2166136261u; /* FNV-1a */
  for (size_t i = 0; i < n; i++) h = (h ^ (unsigned char)s[i]) * 16777619u;
  return h;
}

bool intern_init(Interner *in, Arena *a) {
  in->arena = a;
  in->nbuckets = 256;
  in->count = 0;
  in->buckets = arena_calloc(a, in->nbuckets, sizeof *in->buckets);
  return in->buckets != NULL;
}

static const struct { const char *s; int tok; } keyword_list[] = {
#define KW_ENTRY(id, text, cls) {text, TOK_##id},
    LANG_KEYWORDS(KW_ENTRY)
#undef KW_ENTRY
};

Name *intern(Interner *in, const char *s, size_t len) {
  uint32_t h = hash_bytes(s, len);
  for (Name *n = in->buckets[h & (in->nbuckets - 1)]; n; n = n->next)
    if (n->hash == h && n->len == len && !memcmp(n->s, s, len)) return n;
  if (in->count >= in->nbuckets) { /* grow: rehash into a table twice as large */
    size_t nb = in->nbuckets * 2;
    Name **b = arena_calloc(in->arena, nb, sizeof *b);
    if (!b) return NULL;
    for (size_t i = 0; i < in->nbuckets; i++)
      for (Name *n = in->buckets[i], *next; n; n = next) {
        next = n->next;
        n->next = b[n->hash & (nb - 1)];
        b[n->hash & (nb - 1)] = n;
      }
    in->buckets = b;
    in->nbuckets = nb;
  }
  Name *n = arena_alloc(in->arena, sizeof *n);
  char *copy = n ? arena_strndup(in->arena, s, len) : NULL;
  if (!copy) return NULL;
  n->s = copy;
  n->len = (uint32_t)len;
  n->hash = h;
  n->kw = 0;
  for (size_t i = 0; i < sizeof keyword_list / sizeof keyword_list[0]; i++)
    if (strlen(keyword_list[i].s) == len && !memcmp(keyword_list[i].s, s, len)) n->kw = keyword_list[i].tok;
  n->unit = unit_lookup(s, len) + 1;
  n->next = in->buckets[h & (in->nbuckets - 1)];
  in->buckets[h & (in->nbuckets - 1)] = n;
  in->count++;
  return n;
}
