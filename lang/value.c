/* value.c: the evaluator's values (numbers with dimensions, strings, lists, records): making,
 * describing, printing as text, comparing; records and their fields. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "eval_impl.h"

Value v_num(double x, HlDim d, const UnitSpec *du) {
  Value v;
  memset(&v, 0, sizeof v);
  v.kind = V_NUM;
  v.num = x;
  v.dim = d;
  v.u.du = du;
  return v;
}

Value v_plain(double x) {
  HlDim z = {{0}};
  return v_num(x, z, NULL);
}

Value v_bool(bool b) {
  Value v;
  memset(&v, 0, sizeof v);
  v.kind = V_BOOL;
  v.num = b;
  return v;
}

Value v_str(const char *s, uint32_t len) {
  Value v;
  memset(&v, 0, sizeof v);
  v.kind = V_STR;
  v.u.str.s = s;
  v.u.str.len = len;
  return v;
}

Value v_poison(void) {
  Value v;
  memset(&v, 0, sizeof v);
  v.kind = V_NONE;
  v.num = 1;
  return v;
}

bool v_is_poison(Value v) { return v.kind == V_NONE; }

const char *v_kind_name(Value v) {
  switch (v.kind) {
  case V_NUM: return dim_zero(v.dim) ? "a plain number" : "a number with a unit";
  case V_BOOL: return "a boolean";
  case V_STR: return "a string";
  case V_LIST: return "a list";
  case V_REC:
    if (v.u.r->kind) return "a block";
    return "a record";
  case V_FN: case V_BUILTIN: return "a function";
  case V_EXPR: return "a symbolic expression";
  case V_SET: return "a symbolic set";
  default: return "nothing";
  }
}

const char *const v_block_words[] = {"record", "subject", "model", "condition", "trials",
                                          "problem", "adaptation", "report"};

const char *v_describe(Value v, char *buf, size_t n) {
  if (v.kind == V_NUM) return dim_describe(v.dim, buf, n);
  if (v.kind == V_REC && v.u.r->kind) {
    snprintf(buf, n, "the %s block '%s'", v_block_words[v.u.r->kind], v.u.r->name ? v.u.r->name : "?");
    return buf;
  }
  if (v.kind == V_REC && v.u.r->tag) {
    snprintf(buf, n, "a %s(...) record", v.u.r->tag);
    return buf;
  }
  if (v.kind == V_EXPR) {
    char t[64];
    snprintf(buf, n, "a symbolic expression in %s", dim_zero(v.u.x->dim) ? "no unit" : dim_si_text(v.u.x->dim, t, sizeof t));
    return buf;
  }
  snprintf(buf, n, "%s", v_kind_name(v));
  return buf;
}

void v_text_put(VText *t, const char *s, size_t n) {
  if (t->fail) return;
  if ((t->budget -= (long)n) < 0) {
    t->fail = true;
    return;
  }
  if (t->n + n + 1 > t->cap) {
    size_t cap = t->cap ? t->cap * 2 : 64;
    while (cap < t->n + n + 1) cap *= 2;
    char *q = hl_realloc(t->p, cap);
    if (!q) {
      t->fail = true;
      return;
    }
    t->p = q;
    t->cap = cap;
  }
  memcpy(t->p + t->n, s, n);
  t->n += n;
  t->p[t->n] = '\0';
}

void v_text_puts(VText *t, const char *s) { v_text_put(t, s, strlen(s)); }

void lang_fmt_num(double x, char *buf, size_t n) {
  if (x == 0) x = 0; /* no "-0" */
  if (isinf(x)) snprintf(buf, n, x > 0 ? "inf" : "-inf");
  else if (isnan(x)) snprintf(buf, n, "nan");
  else if (x == floor(x) && fabs(x) < 1e15) snprintf(buf, n, "%.0f", x);
  else snprintf(buf, n, "%.15g", x);
}

static void text_value(Ev *ev, VText *t, Value v, bool quote, int depth) {
  char b[128];
  if (depth > 300) { /* deeper values (built by many bindings) print abbreviated */
    v_text_puts(t, "...");
    return;
  }
  switch (v.kind) {
  case V_NUM:
    if (v.u.du) {
      lang_fmt_num(v.num / v.u.du->factor, b, sizeof b);
      v_text_puts(t, b);
      v_text_puts(t, " ");
      v_text_puts(t, v.u.du->text);
    } else {
      lang_fmt_num(v.num, b, sizeof b);
      v_text_puts(t, b);
      if (!dim_zero(v.dim)) {
        v_text_puts(t, " ");
        v_text_puts(t, dim_si_text(v.dim, b, sizeof b));
      }
    }
    break;
  case V_BOOL: v_text_puts(t, v.num ? "true" : "false"); break;
  case V_STR:
    if (quote) v_text_puts(t, "\"");
    v_text_put(t, v.u.str.s, v.u.str.len);
    if (quote) v_text_puts(t, "\"");
    break;
  case V_LIST:
    v_text_puts(t, "[");
    for (uint32_t i = 0; i < v.u.l->n && !t->fail; i++) {
      if (i) v_text_puts(t, ", ");
      text_value(ev, t, v.u.l->v[i], true, depth + 1);
    }
    v_text_puts(t, "]");
    break;
  case V_REC: {
    Rec *r = v.u.r;
    if (r->kind) {
      v_text_puts(t, v_block_words[r->kind]);
      v_text_puts(t, " ");
      v_text_puts(t, r->name ? r->name : "?");
      break;
    }
    if (r->tag) v_text_puts(t, r->tag);
    v_text_puts(t, r->tag ? "(" : "{");
    for (uint32_t i = 0; i < r->n && !t->fail; i++) {
      if (i) v_text_puts(t, ", ");
      v_text_puts(t, r->keys[i]->s);
      v_text_puts(t, " = ");
      text_value(ev, t, r->vals[i], true, depth + 1);
    }
    v_text_puts(t, r->tag ? ")" : "}");
    break;
  }
  case V_FN:
    v_text_puts(t, "<fn ");
    v_text_puts(t, v.u.f->name ? v.u.f->name->s : "anonymous");
    v_text_puts(t, ">");
    break;
  case V_BUILTIN:
    v_text_puts(t, "<builtin ");
    v_text_puts(t, bi_name(v.u.bi));
    v_text_puts(t, ">");
    break;
  case V_EXPR: {
    size_t n;
    char *s = plan_expr_text(v.u.x, &n);
    if (!s) {
      t->fail = true;
      break;
    }
    v_text_put(t, s, n);
    hl_free(s);
    break;
  }
  case V_SET: v_text_puts(t, plan_set_name((HlSetKind)v.u.set)); break;
  default: v_text_puts(t, "<error>");
  }
}

char *v_to_text(Ev *ev, Value v, size_t *len) {
  if (v.kind == V_STR) {
    *len = v.u.str.len;
    return (char *)v.u.str.s;
  }
  VText t = {0};
  t.budget = 1 << 24;
  text_value(ev, &t, v, false, 0);
  char *r = NULL;
  if (!t.fail) r = arena_strndup(ev->a, t.p ? t.p : "", t.n);
  hl_free(t.p);
  *len = t.fail ? 0 : t.n;
  return r;
}

static bool equal_at(Value a, Value b, int depth);
bool v_equal(Value a, Value b) { return equal_at(a, b, 0); }

/* Deep equality of lists (values built by many bindings can nest deeply: compare the rest by
 * identity past a fixed depth rather than recurse without bound). */
static bool equal_at(Value a, Value b, int depth) {
  if (a.kind != b.kind) return false;
  if (depth > 200 && a.kind == V_LIST) return a.u.l == b.u.l;
  switch (a.kind) {
  case V_NUM: return a.num == b.num && dim_eq(a.dim, b.dim);
  case V_BOOL: return a.num == b.num;
  case V_STR: return a.u.str.len == b.u.str.len && !memcmp(a.u.str.s, b.u.str.s, a.u.str.len);
  case V_LIST:
    if (a.u.l->n != b.u.l->n) return false;
    for (uint32_t i = 0; i < a.u.l->n; i++)
      if (!equal_at(a.u.l->v[i], b.u.l->v[i], depth + 1)) return false;
    return true;
  case V_REC: return a.u.r == b.u.r;
  case V_FN: return a.u.f == b.u.f;
  case V_BUILTIN: return a.u.bi == b.u.bi;
  case V_EXPR: return a.u.x == b.u.x;
  case V_SET: return a.u.set == b.u.set;
  default: return false;
  }
}

/* ---- records ------------------------------------------------------------------------------- */
Rec *rec_new(Ev *ev, uint32_t cap) {
  Rec *r = arena_calloc(ev->a, 1, sizeof *r);
  if (!r) return NULL;
  if (cap < 4) cap = 4;
  r->keys = arena_alloc(ev->a, cap * sizeof *r->keys);
  r->vals = arena_alloc(ev->a, cap * sizeof *r->vals);
  r->spans = arena_alloc(ev->a, cap * sizeof *r->spans);
  if (!r->keys || !r->vals || !r->spans) return NULL;
  r->cap = cap;
  return r;
}

Rec *rec_copy(Ev *ev, const Rec *src) {
  Rec *r = rec_new(ev, src->n + 4);
  if (!r) return NULL;
  memcpy(r->keys, src->keys, src->n * sizeof *r->keys);
  memcpy(r->vals, src->vals, src->n * sizeof *r->vals);
  memcpy(r->spans, src->spans, src->n * sizeof *r->spans);
  r->n = src->n;
  r->kind = src->kind;
  r->tag = src->tag;
  r->name = src->name;
  r->decl = src->decl;
  return r;
}

enum { REC_LINEAR = 12 };

static bool rec_reindex(Ev *ev, Rec *r) {
  uint32_t cap = 32;
  while (cap < r->n * 2) cap *= 2;
  uint32_t *ix = arena_calloc(ev->a, cap, sizeof *ix);
  if (!ix) return false;
  for (uint32_t i = 0; i < r->n; i++) {
    uint32_t h = r->keys[i]->hash & (cap - 1);
    while (ix[h]) h = (h + 1) & (cap - 1);
    ix[h] = i + 1;
  }
  r->index = ix;
  r->index_cap = cap;
  r->index_n = r->n;
  return true;
}

int rec_find(Rec *r, const Name *k) {
  if (r->n <= REC_LINEAR || !r->index || r->index_n != r->n) {
    for (uint32_t i = 0; i < r->n; i++)
      if (r->keys[i] == k) return (int)i;
    return -1;
  }
  uint32_t h = k->hash & (r->index_cap - 1);
  while (r->index[h]) {
    if (r->keys[r->index[h] - 1] == k) return (int)r->index[h] - 1;
    h = (h + 1) & (r->index_cap - 1);
  }
  return -1;
}

Value *rec_get(Rec *r, const Name *k) {
  int i = rec_find(r, k);
  return i < 0 ? NULL : &r->vals[i];
}

bool rec_put(Ev *ev, Rec *r, Name *k, Value v, Span sp) {
  int i = rec_find(r, k);
  if (i >= 0) {
    r->vals[i] = v;
    r->spans[i] = sp;
    return true;
  }
  if (r->n == r->cap) {
    uint32_t cap = r->cap * 2;
    Name **keys = arena_alloc(ev->a, cap * sizeof *keys);
    Value *vals = arena_alloc(ev->a, cap * sizeof *vals);
    Span *spans = arena_alloc(ev->a, cap * sizeof *spans);
    if (!keys || !vals || !spans) return false;
    memcpy(keys, r->keys, r->n * sizeof *keys);
    memcpy(vals, r->vals, r->n * sizeof *vals);
    memcpy(spans, r->spans, r->n * sizeof *spans);
    r->keys = keys;
    r->vals = vals;
    r->spans = spans;
    r->cap = cap;
  }
  r->keys[r->n] = k;
  r->vals[r->n] = v;
  r->spans[r->n] = sp;
  r->n++;
  if (r->n > REC_LINEAR) {
    if (!r->index || r->index_cap < r->n * 2) {
      if (!rec_reindex(ev, r)) return false;
    } else {
      uint32_t h = k->hash & (r->index_cap - 1);
      while (r->index[h]) h = (h + 1) & (r->index_cap - 1);
      r->index[h] = r->n;
      r->index_n = r->n;
    }
  }
  return true;
}
