/* results_json_read.c: results.json reader. A small JSON parser builds a tree in an arena
 * (every value remembers its line and column), then the tree is mapped onto a Results.
 * Errors name the file, line and column and what was expected there. Unknown keys are
 * ignored (newer writers may add some); missing numbers read as NaN; the job's identity
 * (subject, condition, trial, guess, status) and the format header are required. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "results_impl.h"
#include "hypoload/fs.h"
#include "hypoload/utf8.h"

#define MAX_DEPTH 64 /* deeper than any results file; guards the recursive parser */

typedef enum { J_NULL, J_BOOL, J_NUM, J_STR, J_ARR, J_OBJ } JType;
typedef struct JVal JVal;
struct JVal {
  JType type;
  int line, col;
  double num;        /* J_NUM, J_BOOL (0/1) */
  const char *str;   /* J_STR */
  size_t n;          /* J_ARR, J_OBJ: members */
  JVal **items;      /* size n */
  const char **keys; /* J_OBJ: size n */
};

typedef struct {
  const char *name, *s, *end, *p;
  int line;
  const char *line_start;
  Arena *a;
  HlError *err;
  int failed;
} P;

static int perr(P *p, int line, int col, const char *fmt, ...) {
  if (!p->failed && p->err) {
    char what[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    p->err->code = HL_ERR_SYNTAX;
    snprintf(p->err->msg, sizeof p->err->msg, "%s:%d:%d: %s", p->name, line, col, what);
  }
  p->failed = 1;
  return HL_ERR_SYNTAX;
}

static int col_of(P *p) { return (int)(p->p - p->line_start) + 1; }

static void skip_ws(P *p) {
  while (p->p < p->end) {
    char c = *p->p;
    if (c == '\n') { p->line++; p->line_start = p->p + 1; }
    else if (c != ' ' && c != '\t' && c != '\r') break;
    p->p++;
  }
}

static JVal *new_val(P *p, JType t) {
  JVal *v = arena_calloc(p->a, 1, sizeof *v);
  if (!v) { perr(p, p->line, col_of(p), "out of memory"); return NULL; }
  v->type = t;
  v->line = p->line;
  v->col = col_of(p);
  return v;
}

static int hex4(const char *s, unsigned *out) {
  unsigned v = 0;
  for (int i = 0; i < 4; i++) {
    char c = s[i];
    v <<= 4;
    if (c >= '0' && c <= '9') v |= (unsigned)(c - '0');
    else if (c >= 'a' && c <= 'f') v |= (unsigned)(c - 'a' + 10);
    else if (c >= 'A' && c <= 'F') v |= (unsigned)(c - 'A' + 10);
    else return -1;
  }
  *out = v;
  return 0;
}

/* string: the opening quote is at p->p. */
static const char *parse_string(P *p) {
  int line = p->line, col = col_of(p);
  const char *q = ++p->p;
  while (q < p->end && *q != '"') q += (*q == '\\' && q + 1 < p->end) ? 2 : 1;
  if (q >= p->end) { perr(p, line, col, "unterminated string (expected '\"')"); return NULL; }
  char *o = arena_alloc(p->a, (size_t)(q - p->p) + 1);
  if (!o) { perr(p, line, col, "out of memory"); return NULL; }
  size_t k = 0;
  while (p->p < q) {
    unsigned char c = (unsigned char)*p->p;
    if (c < 0x20) { perr(p, p->line, col_of(p), "control character inside a string"); return NULL; }
    if (c != '\\') { o[k++] = (char)c; p->p++; continue; }
    char e = p->p[1];
    p->p += 2;
    switch (e) {
    case '"': o[k++] = '"'; break;
    case '\\': o[k++] = '\\'; break;
    case '/': o[k++] = '/'; break;
    case 'b': o[k++] = '\b'; break;
    case 'f': o[k++] = '\f'; break;
    case 'n': o[k++] = '\n'; break;
    case 'r': o[k++] = '\r'; break;
    case 't': o[k++] = '\t'; break;
    case 'u': {
      unsigned cp;
      if (q - p->p < 4 || hex4(p->p, &cp) < 0) {
        perr(p, p->line, col_of(p), "expected 4 hex digits after \\u");
        return NULL;
      }
      p->p += 4;
      if (cp >= 0xD800 && cp < 0xDC00 && q - p->p >= 6 && p->p[0] == '\\' && p->p[1] == 'u') {
        unsigned lo;
        if (hex4(p->p + 2, &lo) == 0 && lo >= 0xDC00 && lo < 0xE000) {
          cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          p->p += 6;
        }
      }
      if (cp == 0) { perr(p, p->line, col_of(p), "\\u0000 is not allowed in a string"); return NULL; }
      k += utf8_encode(cp, o + k); /* \uXXXX (6 bytes) never needs more than 4 UTF-8 bytes */
      break;
    }
    default: perr(p, p->line, col_of(p) - 1, "unknown escape '\\%c'", e); return NULL;
    }
  }
  o[k] = 0;
  p->p = q + 1;
  return o;
}

static JVal *parse_value(P *p, int depth);

/* Growable pointer list in the arena (doubling; old copies are left in the arena). */
static int push(P *p, void ***arr, size_t n, size_t *cap, void *v) {
  if (n == *cap) {
    size_t c = *cap ? *cap * 2 : 8;
    void **a = arena_alloc(p->a, c * sizeof *a);
    if (!a) return perr(p, p->line, col_of(p), "out of memory");
    if (n) memcpy(a, *arr, n * sizeof *a);
    *arr = a;
    *cap = c;
  }
  (*arr)[n] = v;
  return 0;
}

static JVal *parse_container(P *p, int depth, int is_obj) {
  JVal *v = new_val(p, is_obj ? J_OBJ : J_ARR);
  if (!v) return NULL;
  int line = p->line, col = col_of(p);
  char closer = is_obj ? '}' : ']';
  size_t cap = 0, kcap = 0;
  p->p++;
  skip_ws(p);
  if (p->p < p->end && *p->p == closer) { p->p++; return v; }
  for (;;) {
    skip_ws(p);
    if (is_obj) {
      if (p->p >= p->end || *p->p != '"') {
        perr(p, p->line, col_of(p), "expected a key string (in the object opened at line %d)", line);
        return NULL;
      }
      const char *k = parse_string(p);
      if (!k) return NULL;
      skip_ws(p);
      if (p->p >= p->end || *p->p != ':') { perr(p, p->line, col_of(p), "expected ':' after key \"%s\"", k); return NULL; }
      p->p++;
      if (push(p, (void ***)&v->keys, v->n, &kcap, (void *)k) < 0) return NULL;
    }
    JVal *item = parse_value(p, depth + 1);
    if (!item) return NULL;
    if (push(p, (void ***)&v->items, v->n, &cap, item) < 0) return NULL;
    v->n++;
    skip_ws(p);
    if (p->p < p->end && *p->p == ',') { p->p++; continue; }
    if (p->p < p->end && *p->p == closer) { p->p++; return v; }
    perr(p, p->line, col_of(p), "expected ',' or '%c' (to close the %s opened at line %d, column %d)",
         closer, is_obj ? "object" : "array", line, col);
    return NULL;
  }
}

static JVal *parse_value(P *p, int depth) {
  skip_ws(p);
  if (depth > MAX_DEPTH) { perr(p, p->line, col_of(p), "nesting deeper than %d levels", MAX_DEPTH); return NULL; }
  if (p->p >= p->end) { perr(p, p->line, col_of(p), "unexpected end of file (expected a value)"); return NULL; }
  char c = *p->p;
  if (c == '{' || c == '[') return parse_container(p, depth, c == '{');
  if (c == '"') {
    JVal *v = new_val(p, J_STR);
    if (v && !(v->str = parse_string(p))) return NULL;
    return v;
  }
  static const struct { const char *word; JType t; double v; } words[] = {
      {"true", J_BOOL, 1}, {"false", J_BOOL, 0}, {"null", J_NULL, 0}};
  for (size_t i = 0; i < 3; i++) {
    size_t n = strlen(words[i].word);
    if ((size_t)(p->end - p->p) >= n && memcmp(p->p, words[i].word, n) == 0) {
      JVal *v = new_val(p, words[i].t);
      if (v) v->num = words[i].v;
      p->p += n;
      return v;
    }
  }
  if (c == '-' || (c >= '0' && c <= '9')) {
    /* JSON number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)? */
    const char *q = p->p;
    char buf[64];
    size_t k = 0;
    int ok = 1;
    if (q < p->end && *q == '-') q++;
    if (q < p->end && *q == '0') q++;
    else if (q < p->end && *q >= '1' && *q <= '9') while (q < p->end && *q >= '0' && *q <= '9') q++;
    else ok = 0;
    if (ok && q < p->end && *q == '.') {
      q++;
      if (!(q < p->end && *q >= '0' && *q <= '9')) ok = 0;
      while (q < p->end && *q >= '0' && *q <= '9') q++;
    }
    if (ok && q < p->end && (*q == 'e' || *q == 'E')) {
      q++;
      if (q < p->end && (*q == '+' || *q == '-')) q++;
      if (!(q < p->end && *q >= '0' && *q <= '9')) ok = 0;
      while (q < p->end && *q >= '0' && *q <= '9') q++;
    }
    if (!ok || (size_t)(q - p->p) >= sizeof buf) { perr(p, p->line, col_of(p), "malformed number"); return NULL; }
    memcpy(buf, p->p, (size_t)(q - p->p));
    buf[k = (size_t)(q - p->p)] = 0;
    JVal *v = new_val(p, J_NUM);
    if (!v) return NULL;
    v->num = strtod(buf, NULL); /* overflow gives +-HUGE_VAL, which is what the text says */
    p->p = q;
    return v;
  }
  perr(p, p->line, col_of(p), "unexpected character '%c' (expected a value)", c);
  return NULL;
}

/* ---- mapping the tree onto Results ---------------------------------------------------------- */

typedef struct {
  P *p;
  Results *r;
} M;

static const char *type_name(JType t) {
  static const char *n[] = {"null", "a boolean", "a number", "a string", "an array", "an object"};
  return n[t];
}

static const JVal *get(const JVal *o, const char *k) {
  for (size_t i = 0; o && o->type == J_OBJ && i < o->n; i++)
    if (strcmp(o->keys[i], k) == 0) return o->items[i];
  return NULL;
}

static int expect(M *m, const JVal *v, JType t, const char *what) {
  if (v && v->type == t) return 0;
  if (!v) return perr(m->p, 0, 0, "%s: missing (expected %s)", what, type_name(t));
  return perr(m->p, v->line, v->col, "%s: expected %s, found %s", what, type_name(t), type_name(v->type));
}

/* A number: JSON number, null (NaN) or "Infinity"/"-Infinity"/"NaN". Missing: NaN. */
static int number(M *m, const JVal *o, const char *k, double *out) {
  const JVal *v = get(o, k);
  if (!v || v->type == J_NULL) { *out = NAN; return 0; }
  if (v->type == J_NUM) { *out = v->num; return 0; }
  if (v->type == J_STR) {
    if (strcmp(v->str, "Infinity") == 0) { *out = INFINITY; return 0; }
    if (strcmp(v->str, "-Infinity") == 0) { *out = -INFINITY; return 0; }
    if (strcmp(v->str, "NaN") == 0) { *out = NAN; return 0; }
  }
  return perr(m->p, v->line, v->col, "\"%s\": expected a number, null or \"Infinity\", found %s", k,
              v->type == J_STR ? "a string" : type_name(v->type));
}

static int integer(M *m, const JVal *o, const char *k, long *out, long dflt) {
  const JVal *v = get(o, k);
  if (!v || v->type == J_NULL) { *out = dflt; return 0; }
  if (v->type != J_NUM || v->num != floor(v->num) || fabs(v->num) > 9e15)
    return perr(m->p, v->line, v->col, "\"%s\": expected an integer", k);
  *out = (long)v->num;
  return 0;
}

static int boolean(M *m, const JVal *o, const char *k, int *out) {
  const JVal *v = get(o, k);
  if (!v) { *out = 0; return 0; }
  if (v->type != J_BOOL) return perr(m->p, v->line, v->col, "\"%s\": expected true or false", k);
  *out = v->num != 0;
  return 0;
}

/* A string copied into the Results; missing: "" unless required. */
static int string(M *m, const JVal *o, const char *k, const char **out, int required) {
  const JVal *v = get(o, k);
  if (!v && !required) { *out = results_strdup(m->r, ""); return *out ? 0 : perr(m->p, 0, 0, "out of memory"); }
  if (!v) return perr(m->p, o->line, o->col, "\"%s\": missing (expected a string in this object)", k);
  if (v->type != J_STR) return perr(m->p, v->line, v->col, "\"%s\": expected a string, found %s", k, type_name(v->type));
  if (!(*out = results_strdup(m->r, v->str))) return perr(m->p, v->line, v->col, "out of memory");
  return 0;
}

/* An optional array member; NULL if missing. */
static int array(M *m, const JVal *o, const char *k, const JVal **out) {
  const JVal *v = get(o, k);
  *out = NULL;
  if (!v || v->type == J_NULL) return 0;
  if (v->type != J_ARR) return perr(m->p, v->line, v->col, "\"%s\": expected an array, found %s", k, type_name(v->type));
  *out = v;
  return 0;
}

static int object(M *m, const JVal *o, const char *k, const JVal **out) {
  const JVal *v = get(o, k);
  *out = NULL;
  if (!v || v->type == J_NULL) return 0;
  if (v->type != J_OBJ) return perr(m->p, v->line, v->col, "\"%s\": expected an object, found %s", k, type_name(v->type));
  *out = v;
  return 0;
}

static int item_obj(M *m, const JVal *arr, size_t i, const char *what) {
  return expect(m, arr->items[i], J_OBJ, what);
}

/* Array of numbers into arena memory (NULL if empty). */
static int numbers(M *m, const JVal *o, const char *k, double **out, size_t *n) {
  const JVal *a;
  *out = NULL;
  *n = 0;
  if (array(m, o, k, &a) < 0) return -1;
  if (!a || a->n == 0) return 0;
  double *x = arena_alloc(&m->r->arena, a->n * sizeof *x);
  if (!x) return perr(m->p, a->line, a->col, "out of memory");
  for (size_t i = 0; i < a->n; i++) {
    const JVal *v = a->items[i];
    if (v->type == J_NUM) x[i] = v->num;
    else if (v->type == J_NULL) x[i] = NAN;
    else if (v->type == J_STR && strcmp(v->str, "Infinity") == 0) x[i] = INFINITY;
    else if (v->type == J_STR && strcmp(v->str, "-Infinity") == 0) x[i] = -INFINITY;
    else return perr(m->p, v->line, v->col, "\"%s\"[%zu]: expected a number, found %s", k, i, type_name(v->type));
  }
  *out = x;
  *n = a->n;
  return 0;
}

static int stat(M *m, const JVal *o, const char *k, ResultsStat *s) {
  const JVal *v;
  long n;
  if (object(m, o, k, &v) < 0) return -1;
  if (!v) { *s = (ResultsStat){NAN, NAN, 0}; return 0; }
  if (number(m, v, "mean", &s->mean) < 0 || number(m, v, "sd", &s->sd) < 0 || integer(m, v, "n", &n, 0) < 0) return -1;
  if (n < 0) return perr(m->p, v->line, v->col, "\"%s\".n: expected a count >= 0", k);
  s->n = (size_t)n;
  return 0;
}

/* Index of name among the declared names, or an error naming both. */
static int index_of(M *m, const JVal *at, const char *name, const char *const *names, size_t n,
                    const char *what, size_t *out) {
  for (size_t i = 0; i < n; i++)
    if (strcmp(names[i], name) == 0) { *out = i; return 0; }
  return perr(m->p, at->line, at->col, "%s \"%s\" is not declared in the top-level list", what, name);
}

static int muscle_index(M *m, const JVal *at, const char *name, size_t *out) {
  if (strcmp(name, "sum") == 0 && m->r->nmuscles) { *out = m->r->nmuscles; return 0; }
  return index_of(m, at, name, m->r->muscle_names, m->r->nmuscles, "muscle", out);
}

static int name_list(M *m, const JVal *root, const char *k, const char **dst, size_t *count, size_t max) {
  const JVal *a;
  if (array(m, root, k, &a) < 0) return -1;
  *count = 0;
  if (!a) return 0;
  if (a->n > max) return perr(m->p, a->line, a->col, "\"%s\": at most %zu names expected, found %zu", k, max, a->n);
  for (size_t i = 0; i < a->n; i++) {
    if (expect(m, a->items[i], J_STR, k) < 0) return -1;
    if (!(dst[i] = results_strdup(m->r, a->items[i]->str))) return perr(m->p, 0, 0, "out of memory");
  }
  *count = a->n;
  return 0;
}

static int adapt_params(M *m, const JVal *o) {
  AdaptParams *p = &m->r->adapt;
  const JVal *v;
  long reps, spw;
  if (object(m, o, "adaptation", &v) < 0) return -1;
  if (!v) return 0; /* defaults from results_new */
  const char *law;
  if (string(m, v, "law", &law, 0) < 0) return -1;
  if (*law) p->law = law;
  struct { const char *k; double *x; } f[] = {
      {"tau", &p->tau}, {"delta", &p->delta}, {"c_max", &p->c_max}, {"threshold", &p->threshold},
      {"target", &p->target}, {"disuse_rate", &p->disuse_rate}, {"disuse_floor", &p->disuse_floor},
      {"baseline_csa", &p->baseline_csa}, {"weeks", &p->weeks}, {"set_rest", &p->set_rest},
      {"session_budget", &p->session_budget}, {"max_reps", &p->max_reps}};
  for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
    double x;
    if (number(m, v, f[i].k, &x) < 0) return -1;
    if (!isnan(x)) *f[i].x = x;
  }
  if (integer(m, v, "reps_per_set", &reps, p->reps_per_set) < 0 ||
      integer(m, v, "sessions_per_week", &spw, p->sessions_per_week) < 0)
    return -1;
  p->reps_per_set = (int)reps;
  p->sessions_per_week = (int)spw;
  return 0;
}

/* The adaptation status named name ("ADAPT_OK", ...) into *code; 0 when no status has it. */
static int status_code(const char *name, int *code) {
#define ADAPT_STATUS_MATCH(id, value, text) \
  if (strcmp(#id, name) == 0) return *code = id, 1;
  ADAPT_STATUS_LIST(ADAPT_STATUS_MATCH)
#undef ADAPT_STATUS_MATCH
  return 0;
}

static int prescription(M *m, const JVal *o, ResultsCondition *c) {
  const JVal *v;
  if (object(m, o, "prescription", &v) < 0) return -1;
  c->has_prescription = v != NULL;
  if (!v) return 0;
  AdaptPrescription *x = &c->rx;
  long nh, sets, sess, ws, wr;
  const char *st;
  if (integer(m, v, "n_hops", &nh, 0) < 0 || number(m, v, "reps_mean", &x->reps_mean) < 0 ||
      number(m, v, "reps_sd", &x->reps_sd) < 0 || number(m, v, "stimulus_mean", &x->stimulus_mean) < 0 ||
      number(m, v, "rep_duration", &x->rep_duration) < 0 ||
      integer(m, v, "sets_per_session", &sets, -1) < 0 || integer(m, v, "sessions", &sess, 0) < 0 ||
      integer(m, v, "weekly_sets", &ws, 0) < 0 || integer(m, v, "weekly_reps", &wr, 0) < 0 ||
      number(m, v, "session_time", &x->session_time) < 0 || boolean(m, v, "feasible", &x->feasible) < 0 ||
      number(m, v, "c_end", &x->c_end) < 0 || string(m, v, "status", &st, 0) < 0)
    return -1;
  if (nh < 0) return perr(m->p, v->line, v->col, "\"n_hops\": expected a count >= 0");
  x->n_hops = (size_t)nh;
  x->sets_per_session = sets;
  x->sessions = sess;
  x->weekly_sets = ws;
  x->weekly_reps = wr;
  int code = ADAPT_OK;
  if (*st && !status_code(st, &code)) {
    const JVal *sv = get(v, "status");
    return perr(m->p, sv->line, sv->col, "\"status\": unknown adaptation status \"%s\"", st);
  }
  x->status = code;
  return 0;
}

/* A list of check findings (ResultsFinding) into *dst. */
/* The condition's band over the assumptions ("sensitivity"; absent: none). */
static int sens_band(M *m, const JVal *o, ResultsCondition *c) {
  const JVal *v, *a;
  ResultsSensBand *b = &c->band;
  if (object(m, o, "sensitivity", &v) < 0) return -1;
  if (!v) return 0;
  if (number(m, v, "reps_low", &b->reps_low) < 0 || number(m, v, "reps_high", &b->reps_high) < 0 ||
      integer(m, v, "sets_low", &b->sets_low, -1) < 0 || integer(m, v, "sets_high", &b->sets_high, -1) < 0 ||
      string(m, v, "dominant", &b->dominant, 0) < 0 || array(m, v, "tried", &a) < 0)
    return -1;
  if (a && a->n) {
    b->tried = arena_calloc(&m->r->arena, a->n, sizeof *b->tried);
    if (!b->tried) return perr(m->p, 0, 0, "out of memory");
    for (size_t i = 0; i < a->n; i++) {
      const JVal *e = a->items[i];
      ResultsSensTry *t = &b->tried[i];
      if (item_obj(m, a, i, "sensitivity tried[]") < 0 || string(m, e, "assumption", &t->assumption, 1) < 0 ||
          number(m, e, "change", &t->change) < 0 || number(m, e, "reps", &t->reps) < 0 ||
          integer(m, e, "sets", &t->sets, -1) < 0)
        return -1;
    }
    b->ntried = a->n;
  }
  b->present = 1;
  return 0;
}

static int findings(M *m, const JVal *o, const char *k, ResultsFinding **dst, size_t *n) {
  const JVal *a;
  *dst = NULL, *n = 0;
  if (array(m, o, k, &a) < 0) return -1;
  if (!a || !a->n) return 0;
  ResultsFinding *f = arena_calloc(&m->r->arena, a->n, sizeof *f);
  if (!f) return perr(m->p, 0, 0, "out of memory");
  for (size_t i = 0; i < a->n; i++) {
    const JVal *e = a->items[i];
    if (item_obj(m, a, i, "checks findings[]") < 0 || string(m, e, "name", &f[i].name, 1) < 0 ||
        string(m, e, "where", &f[i].where, 0) < 0 || integer(m, e, "interval", &f[i].interval, -1) < 0 ||
        integer(m, e, "count", &f[i].count, 0) < 0 || number(m, e, "t0", &f[i].t0) < 0 || number(m, e, "t1", &f[i].t1) < 0 ||
        number(m, e, "value", &f[i].value) < 0 || boolean(m, e, "warn", &f[i].warn) < 0)
      return -1;
  }
  *n = a->n;
  *dst = f;
  return 0;
}

static int checks(M *m, const JVal *o, ResultsChecks *c) {
  const JVal *k, *lv;
  if (object(m, o, "checks", &k) < 0) return -1;
  if (!k) return 0;
  const char *light;
  if (string(m, k, "light", &light, 1) < 0) return -1;
  int l = results_light_parse(light);
  lv = get(k, "light");
  if (l < 0) return perr(m->p, lv->line, lv->col, "\"light\": expected \"pass\", \"warning\", \"failure\" or \"none\", found \"%s\"", light);
  c->light = (ResultsLight)l;
  c->done = 1;
  if (string(m, k, "reason", &c->reason, 0) < 0 || integer(m, k, "bounds_total", &c->bounds_total, 0) < 0 ||
      findings(m, k, "bounds", &c->bounds, &c->nbounds) < 0 || findings(m, k, "rows", &c->rows, &c->nrows) < 0 ||
      findings(m, k, "integration", &c->integ, &c->ninteg) < 0 || number(m, k, "max_residual", &c->max_residual) < 0 ||
      string(m, k, "residual_at", &c->residual_at, 0) < 0 || findings(m, k, "mesh", &c->mesh, &c->nmesh) < 0 ||
      number(m, k, "seconds", &c->seconds) < 0 || number(m, k, "mesh_seconds", &c->mesh_seconds) < 0 ||
      findings(m, k, "sensitivity", &c->sens, &c->nsens) < 0 || number(m, k, "sensitivity_seconds", &c->sens_seconds) < 0)
    return -1;
  return 0;
}

static int condition(M *m, const JVal *o) {
  const char *name;
  double g;
  long n;
  if (string(m, o, "name", &name, 1) < 0 || number(m, o, "gravity", &g) < 0 ||
      integer(m, o, "n_jobs", &n, 0) < 0)
    return -1;
  for (size_t i = 0; i < m->r->nconditions; i++)
    if (strcmp(m->r->conditions[i].name, name) == 0)
      return perr(m->p, o->line, o->col, "condition \"%s\" appears twice", name);
  ResultsCondition *c = results_condition_get(m->r, name, g);
  if (!c) return perr(m->p, o->line, o->col, "out of memory");
  c->njobs = n < 0 ? 0 : (size_t)n;
  long nw, nf;
  if (integer(m, o, "n_warnings", &nw, 0) < 0 || integer(m, o, "n_failures", &nf, 0) < 0) return -1;
  c->nwarnings = nw < 0 ? 0 : (size_t)nw, c->nfailures = nf < 0 ? 0 : (size_t)nf;
  const JVal *grf, *a;
  if (object(m, o, "grf", &grf) < 0) return -1;
  if (grf && (stat(m, grf, "peak", &c->grf_peak) < 0 || stat(m, grf, "impulse", &c->grf_impulse) < 0)) return -1;
  if (array(m, o, "joints", &a) < 0) return -1;
  for (size_t i = 0; a && i < a->n; i++) {
    const JVal *e = a->items[i];
    const char *jn;
    size_t k = 0;
    if (item_obj(m, a, i, "conditions[].joints[]") < 0 || string(m, e, "joint", &jn, 1) < 0 ||
        index_of(m, e, jn, m->r->joint_names, m->r->njoints, "joint", &k) < 0 ||
        stat(m, e, "njm_peak", &c->njm_peak[k]) < 0 || stat(m, e, "njm_impulse", &c->njm_impulse[k]) < 0 ||
        stat(m, e, "jrf_peak", &c->jrf_peak[k]) < 0 || stat(m, e, "jrf_impulse", &c->jrf_impulse[k]) < 0)
      return -1;
  }
  if (array(m, o, "quadriceps", &a) < 0) return -1;
  for (size_t i = 0; a && i < a->n; i++) {
    const JVal *e = a->items[i];
    const char *mn;
    size_t k = 0;
    if (item_obj(m, a, i, "conditions[].quadriceps[]") < 0 || string(m, e, "muscle", &mn, 1) < 0 ||
        muscle_index(m, e, mn, &k) < 0 || stat(m, e, "peak", &c->quad_peak[k]) < 0)
      return -1;
  }
  if (prescription(m, o, c) < 0) return -1;
  return sens_band(m, o, c);
}

static int peak_impulse(M *m, const JVal *o, ResultsPeakImpulse *pi) {
  return number(m, o, "peak", &pi->peak) < 0 || number(m, o, "impulse", &pi->impulse) < 0 ? -1 : 0;
}

static int series(M *m, const JVal *o, ResultsJob *j) {
  const JVal *s, *cols;
  if (object(m, o, "series", &s) < 0) return -1;
  if (!s) return 0;
  double *time;
  size_t nt;
  if (numbers(m, s, "time", &time, &nt) < 0 || array(m, s, "columns", &cols) < 0) return -1;
  for (size_t i = 1; i < nt; i++)
    if (!(time[i] > time[i - 1])) {
      const JVal *tv = get(s, "time");
      return perr(m->p, tv->line, tv->col, "\"time\": expected strictly increasing values (entry %zu is %g after %g)",
                  i, time[i], time[i - 1]);
    }
  size_t nc = cols ? cols->n : 0;
  ResultsSeries *sr = &j->series;
  sr->nrows = nt;
  sr->ncols = nc;
  sr->time = time;
  if (!nc) return 0;
  Arena *ar = &m->r->arena;
  sr->names = arena_calloc(ar, nc, sizeof *sr->names);
  sr->groups = arena_calloc(ar, nc, sizeof *sr->groups);
  sr->units = arena_calloc(ar, nc, sizeof *sr->units);
  sr->data = nt ? arena_calloc(ar, nt * nc, sizeof *sr->data) : NULL;
  if (!sr->names || !sr->groups || !sr->units || (nt && !sr->data)) return perr(m->p, 0, 0, "out of memory");
  for (size_t c = 0; c < nc; c++) {
    const JVal *e = cols->items[c];
    double *v;
    size_t nv;
    if (item_obj(m, cols, c, "series.columns[]") < 0 || string(m, e, "name", &sr->names[c], 1) < 0 ||
        string(m, e, "group", &sr->groups[c], 0) < 0 || string(m, e, "unit", &sr->units[c], 0) < 0 ||
        numbers(m, e, "values", &v, &nv) < 0)
      return -1;
    if (nv != nt)
      return perr(m->p, e->line, e->col, "series column \"%s\": expected %zu values (as many as \"time\"), found %zu",
                  sr->names[c], nt, nv);
    if (nt) memcpy(sr->data + c * nt, v, nt * sizeof *v);
  }
  return 0;
}

static int job(M *m, const JVal *o) {
  const char *sub, *cond, *tr, *gs, *st;
  if (string(m, o, "subject", &sub, 1) < 0 || string(m, o, "condition", &cond, 1) < 0 ||
      string(m, o, "trial", &tr, 1) < 0 || string(m, o, "guess", &gs, 1) < 0 ||
      string(m, o, "status", &st, 1) < 0)
    return -1;
  int status = results_job_status_parse(st);
  if (status < 0) {
    const JVal *v = get(o, "status");
    return perr(m->p, v->line, v->col, "\"status\": expected \"converged\", \"failed\" or \"not_run\", found \"%s\"", st);
  }
  ResultsJob *j = results_job_add(m->r, sub, cond, tr, gs);
  if (!j) return perr(m->p, o->line, o->col, "out of memory");
  j->status = (ResultsJobStatus)status;
  const JVal *ip, *terms, *grf, *a;
  long ist = 0, it = 0;
  if (boolean(m, o, "kept", &j->kept) < 0 || object(m, o, "ipopt", &ip) < 0) return -1;
  if (ip && (integer(m, ip, "status", &ist, 0) < 0 || string(m, ip, "message", &j->ipopt_message, 0) < 0 ||
             integer(m, ip, "iterations", &it, 0) < 0))
    return -1;
  j->ipopt_status = (int)ist;
  j->iterations = it;
  if (number(m, o, "solve_time", &j->solve_time) < 0 || string(m, o, "message", &j->message, 0) < 0 ||
      number(m, o, "cost", &j->cost) < 0 || object(m, o, "terms", &terms) < 0 ||
      number(m, o, "body_mass", &j->body_mass) < 0)
    return -1;
  if (terms && terms->n) {
    j->terms = arena_calloc(&m->r->arena, terms->n, sizeof *j->terms);
    if (!j->terms) return perr(m->p, 0, 0, "out of memory");
    for (size_t i = 0; i < terms->n; i++) {
      if (!(j->terms[i].name = results_strdup(m->r, terms->keys[i])) ||
          number(m, terms, terms->keys[i], &j->terms[i].value) < 0)
        return -1;
    }
    j->nterms = terms->n;
  }
  double *win;
  size_t nw;
  if (numbers(m, o, "window", &win, &nw) < 0) return -1;
  if (nw != 0 && nw != 2) {
    const JVal *v = get(o, "window");
    return perr(m->p, v->line, v->col, "\"window\": expected [t0, t1]");
  }
  if (nw == 2) { j->t0 = win[0]; j->t1 = win[1]; }
  if (numbers(m, o, "touchdowns", &j->touchdowns, &j->ntouchdowns) < 0) return -1;
  if (object(m, o, "grf", &grf) < 0) return -1;
  if (grf) {
    if (peak_impulse(m, grf, &j->grf) < 0 || array(m, grf, "cycles", &a) < 0) return -1;
    if (a && a->n) {
      j->grf_cycles = arena_calloc(&m->r->arena, a->n, sizeof *j->grf_cycles);
      if (!j->grf_cycles) return perr(m->p, 0, 0, "out of memory");
      for (size_t i = 0; i < a->n; i++)
        if (item_obj(m, a, i, "grf.cycles[]") < 0 || peak_impulse(m, a->items[i], &j->grf_cycles[i]) < 0) return -1;
      j->ncycles = a->n;
    }
  }
  if (array(m, o, "tracking", &a) < 0) return -1;
  if (a && a->n) {
    j->tracking = arena_calloc(&m->r->arena, a->n, sizeof *j->tracking);
    if (!j->tracking) return perr(m->p, 0, 0, "out of memory");
    for (size_t i = 0; i < a->n; i++) {
      const JVal *e = a->items[i];
      ResultsTracking *t = &j->tracking[i];
      if (item_obj(m, a, i, "tracking[]") < 0 || string(m, e, "signal", &t->name, 1) < 0 ||
          string(m, e, "kind", &t->kind, 0) < 0 || string(m, e, "unit", &t->unit, 0) < 0 ||
          number(m, e, "rmse", &t->rmse) < 0 || number(m, e, "max_error", &t->max_error) < 0 ||
          number(m, e, "threshold", &t->threshold) < 0 || boolean(m, e, "pass", &t->pass) < 0)
        return -1;
    }
    j->ntracking = a->n;
  }
  const JVal *me;
  if (object(m, o, "marker_errors", &me) < 0) return -1;
  if (me) {
    ResultsMarkerErrors *x = &j->marker_errors;
    x->present = 1;
    if (integer(m, me, "frames", &x->frames, 0) < 0 || integer(m, me, "markers", &x->markers, 0) < 0 ||
        number(m, me, "rms", &x->rms) < 0 || number(m, me, "max", &x->max) < 0 ||
        string(m, me, "max_marker", &x->max_marker, 0) < 0 || number(m, me, "max_time", &x->max_time) < 0)
      return -1;
  }
  if (boolean(m, o, "tracking_pass", &j->tracking_pass) < 0 || array(m, o, "reserves", &a) < 0) return -1;
  if (a && a->n) {
    j->reserves = arena_calloc(&m->r->arena, a->n, sizeof *j->reserves);
    if (!j->reserves) return perr(m->p, 0, 0, "out of memory");
    for (size_t i = 0; i < a->n; i++) {
      const JVal *e = a->items[i];
      ResultsReserve *v = &j->reserves[i];
      if (item_obj(m, a, i, "reserves[]") < 0 || string(m, e, "dof", &v->name, 1) < 0 ||
          number(m, e, "peak_reserve", &v->peak_reserve) < 0 || number(m, e, "peak_njm", &v->peak_njm) < 0 ||
          number(m, e, "limit", &v->limit) < 0 || boolean(m, e, "pass", &v->pass) < 0)
        return -1;
    }
    j->nreserves = a->n;
  }
  if (boolean(m, o, "reserves_pass", &j->reserves_pass) < 0 || checks(m, o, &j->check) < 0 ||
      array(m, o, "joints", &a) < 0)
    return -1;
  for (size_t i = 0; a && i < a->n; i++) {
    const JVal *e = a->items[i];
    const char *jn;
    size_t k = 0;
    if (item_obj(m, a, i, "jobs[].joints[]") < 0 || string(m, e, "joint", &jn, 1) < 0 ||
        index_of(m, e, jn, m->r->joint_names, m->r->njoints, "joint", &k) < 0)
      return -1;
    ResultsJoint *jt = &j->joints[k];
    if (number(m, e, "njm_peak", &jt->njm.peak) < 0 || number(m, e, "njm_impulse", &jt->njm.impulse) < 0 ||
        number(m, e, "njm_impulse_abs", &jt->njm_impulse_abs) < 0 ||
        number(m, e, "njm_impulse_raw", &jt->njm_impulse_raw) < 0 ||
        number(m, e, "jrf_peak", &jt->jrf.peak) < 0 || number(m, e, "jrf_impulse", &jt->jrf.impulse) < 0)
      return -1;
  }
  if (array(m, o, "quadriceps", &a) < 0) return -1;
  for (size_t i = 0; a && i < a->n; i++) {
    const JVal *e = a->items[i];
    const char *mn;
    size_t k = 0;
    if (item_obj(m, a, i, "jobs[].quadriceps[]") < 0 || string(m, e, "muscle", &mn, 1) < 0 ||
        muscle_index(m, e, mn, &k) < 0 || peak_impulse(m, e, &j->quads[k]) < 0)
      return -1;
  }
  if (string(m, o, "sto", &j->sto, 0) < 0) return -1;
  return series(m, o, j);
}

/* One entry of "scaling" (results.h ResultsScaling). */
static int scaling(M *m, const JVal *o) {
  const char *subject;
  const JVal *f;
  if (string(m, o, "subject", &subject, 1) < 0 || array(m, o, "factors", &f) < 0) return -1;
  ResultsScaling *x = results_scaling_add(m->r, subject, f ? f->n : 0);
  if (!x) return perr(m->p, 0, 0, "out of memory");
  if (string(m, o, "model", &x->model, 0) < 0 || number(m, o, "mass_before", &x->mass_before) < 0 ||
      number(m, o, "mass_after", &x->mass_after) < 0 || boolean(m, o, "placed", &x->placed) < 0 ||
      integer(m, o, "markers", &x->markers, 0) < 0 || number(m, o, "rms", &x->rms) < 0 ||
      number(m, o, "max", &x->max) < 0 || string(m, o, "max_marker", &x->max_marker, 0) < 0)
    return -1;
  for (size_t b = 0; f && b < f->n; b++) {
    const JVal *e = f->items[b];
    if (item_obj(m, f, b, "scaling[].factors[]") < 0 || string(m, e, "body", &x->bodies[b], 1) < 0 ||
        number(m, e, "x", &x->factors[3 * b]) < 0 || number(m, e, "y", &x->factors[3 * b + 1]) < 0 ||
        number(m, e, "z", &x->factors[3 * b + 2]) < 0)
      return -1;
  }
  return 0;
}

static int document(M *m, const JVal *root) {
  const char *fmt;
  long ver;
  if (expect(m, root, J_OBJ, "the top level") < 0) return -1;
  const JVal *fv = get(root, "format");
  if (!fv || fv->type != J_STR || strcmp(fv->str, RESULTS_FORMAT) != 0)
    return perr(m->p, fv ? fv->line : root->line, fv ? fv->col : root->col,
                "expected \"format\": \"%s\" (this is not a hypoload results file)", RESULTS_FORMAT);
  if (integer(m, root, "schema_version", &ver, -1) < 0) return -1;
  if (ver != RESULTS_SCHEMA_VERSION) {
    const JVal *v = get(root, "schema_version");
    return perr(m->p, v ? v->line : root->line, v ? v->col : root->col,
                "\"schema_version\": expected %d, found %ld", RESULTS_SCHEMA_VERSION, ver);
  }
  (void)fmt;
  const char *study, *version;
  if (string(m, root, "study", &study, 0) < 0 || string(m, root, "hypoload_version", &version, 0) < 0) return -1;
  m->r->study = study;
  m->r->version = version;
  if (name_list(m, root, "joints", m->r->joint_names, &m->r->njoints, RESULTS_MAX_JOINTS) < 0 ||
      name_list(m, root, "muscles", m->r->muscle_names, &m->r->nmuscles, RESULTS_MAX_MUSCLES) < 0 ||
      adapt_params(m, root) < 0)
    return -1;
  const JVal *a;
  if (array(m, root, "conditions", &a) < 0) return -1;
  for (size_t i = 0; a && i < a->n; i++)
    if (item_obj(m, a, i, "conditions[]") < 0 || condition(m, a->items[i]) < 0) return -1;
  if (array(m, root, "jobs", &a) < 0) return -1;
  for (size_t i = 0; a && i < a->n; i++)
    if (item_obj(m, a, i, "jobs[]") < 0 || job(m, a->items[i]) < 0) return -1;
  if (array(m, root, "scaling", &a) < 0) return -1;
  for (size_t i = 0; a && i < a->n; i++)
    if (item_obj(m, a, i, "scaling[]") < 0 || scaling(m, a->items[i]) < 0) return -1;
  return 0;
}

int results_parse_json(const char *name, const char *text, size_t len, Results **out,
                       HlError *err) {
  *out = NULL;
  Arena tree;
  arena_init(&tree);
  P p = {name, text, text + len, text, 1, text, &tree, err, 0};
  if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) p.p = p.line_start = text + 3; /* UTF-8 BOM */
  JVal *root = parse_value(&p, 0);
  if (root) {
    skip_ws(&p);
    if (p.p < p.end) perr(&p, p.line, col_of(&p), "unexpected text after the end of the document");
  }
  Results *r = NULL;
  if (!p.failed) {
    r = results_new("");
    if (!r) perr(&p, 0, 0, "out of memory");
  }
  if (!p.failed) {
    M m = {&p, r};
    document(&m, root);
  }
  arena_free(&tree);
  if (p.failed) {
    results_free(r);
    if (err && strstr(err->msg, "out of memory")) err->code = HL_ERR_NOMEM;
    return err ? err->code : HL_ERR_SYNTAX;
  }
  *out = r;
  return HL_OK;
}

int results_read_json(const char *path, Results **out, HlError *err) {
  *out = NULL;
  char *buf;
  size_t n;
  HlError fe;
  int fst = fs_read_file(path, NULL, &buf, &n, &fe);
  if (fst != HL_OK) {
    int code = fst == HL_ERR_NOMEM ? HL_ERR_NOMEM : HL_ERR_IO;
    if (err) {
      err->code = code;
      snprintf(err->msg, sizeof err->msg, "%s: %.600s", path, fe.msg);
    }
    return code;
  }
  int st = results_parse_json(path, buf, n, out, err);
  hl_free(buf);
  return st;
}
