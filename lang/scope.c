/* scope.c: lexical scopes of the evaluator: bindings defined once per scope, looked up through
 * the parents; scopes no closure captured are recycled by size class. */
#include <string.h>

#include "eval_impl.h"

static int free_class(uint32_t cap) {
  int c = 0;
  while ((2u << c) < cap) c++;
  return (2u << c) == cap && c < 5 ? c : -1;
}

void scope_capture(Scope *s) {
  for (; s && !s->captured; s = s->parent) s->captured = true;
}

void scope_release(Ev *ev, Scope *s) {
  if (!s || s->captured) return;
  int c = free_class(s->cap);
  if (c < 0) return;
  s->next_free = ev->free_scopes[c];
  ev->free_scopes[c] = s;
}

/* One allocation per scope (calls create many small ones): the struct, then its arrays.
 * Released scopes (calls and loop iterations that no closure captured) are reused, so deep or
 * long evaluations do not keep their frames. */
Scope *scope_new(Ev *ev, Scope *parent, uint32_t hint) {
  uint32_t cap = 2;
  while (cap < hint * 2) cap *= 2;
  int c = free_class(cap);
  if (c >= 0 && ev->free_scopes[c]) {
    Scope *s = ev->free_scopes[c];
    ev->free_scopes[c] = s->next_free;
    memset(s->keys, 0, s->cap * sizeof *s->keys);
    s->n = 0;
    s->fields = NULL;
    s->captured = false;
    s->next_free = NULL;
    s->parent = parent;
    return s;
  }
  uint32_t vcap = cap / 2;
  size_t bytes = sizeof(Scope) + vcap * sizeof(Value) + vcap * sizeof(Span) + cap * sizeof(Name *) +
                 vcap * sizeof(Name *) + cap * sizeof(uint32_t);
  char *m = arena_alloc(ev->a, bytes);
  if (!m) return NULL;
  Scope *s = (Scope *)m;
  memset(s, 0, sizeof *s);
  m += sizeof(Scope);
  s->vals = (Value *)m;
  m += vcap * sizeof(Value);
  s->spans = (Span *)m;
  m += vcap * sizeof(Span);
  s->keys = (Name **)m;
  memset(s->keys, 0, cap * sizeof(Name *));
  m += cap * sizeof(Name *);
  s->order = (Name **)m;
  m += vcap * sizeof(Name *);
  s->slot = (uint32_t *)m;
  s->cap = cap;
  s->vcap = vcap;
  s->parent = parent;
  return s;
}

static int scope_find(const Scope *s, const Name *k) {
  uint32_t h = k->hash & (s->cap - 1);
  while (s->keys[h]) {
    if (s->keys[h] == k) return (int)s->slot[h];
    h = (h + 1) & (s->cap - 1);
  }
  return -1;
}

static bool scope_grow(Ev *ev, Scope *s) {
  uint32_t cap = s->cap * 2;
  Name **keys = arena_calloc(ev->a, cap, sizeof *keys);
  uint32_t *slot = arena_alloc(ev->a, cap * sizeof *slot);
  uint32_t vcap = cap / 2;
  Value *vals = arena_alloc(ev->a, vcap * sizeof *vals);
  Span *spans = arena_alloc(ev->a, vcap * sizeof *spans);
  Name **order = arena_alloc(ev->a, vcap * sizeof *order);
  if (!keys || !slot || !vals || !spans || !order) return false;
  memcpy(vals, s->vals, s->n * sizeof *vals);
  memcpy(spans, s->spans, s->n * sizeof *spans);
  memcpy(order, s->order, s->n * sizeof *order);
  for (uint32_t i = 0; i < s->n; i++) {
    uint32_t h = s->order[i]->hash & (cap - 1);
    while (keys[h]) h = (h + 1) & (cap - 1);
    keys[h] = s->order[i];
    slot[h] = i;
  }
  s->keys = keys;
  s->slot = slot;
  s->vals = vals;
  s->spans = spans;
  s->order = order;
  s->cap = cap;
  s->vcap = vcap;
  return true;
}

/* Define k in s; it is an error if k is already defined in this scope. */
bool scope_define(Ev *ev, Scope *s, Name *k, Value v, Span sp) {
  int i = scope_find(s, k);
  if (i >= 0) {
    if (v_is_poison(s->vals[i])) return false;
    int line, col;
    diag_loc(s->spans[i], &line, &col);
    if (s->spans[i].file && s->spans[i].file != sp.file)
      return ev_error(ev, sp, "'%s' is already defined (%s:%d)", k->s, s->spans[i].file->path, line);
    return ev_error(ev, sp, "'%s' is already defined (line %d); bindings cannot be changed", k->s, line);
  }
  if (s->n + 1 > s->vcap && !scope_grow(ev, s)) return ev_oom(ev);
  uint32_t h = k->hash & (s->cap - 1);
  while (s->keys[h]) h = (h + 1) & (s->cap - 1);
  s->keys[h] = k;
  s->slot[h] = s->n;
  s->vals[s->n] = v;
  s->spans[s->n] = sp;
  s->order[s->n] = k;
  s->n++;
  return true;
}

Value *scope_lookup(Scope *s, const Name *k) {
  for (; s; s = s->parent) {
    if (s->fields) {
      Value *v = rec_get(s->fields, k);
      if (v) return v;
    }
    int i = scope_find(s, k);
    if (i >= 0) return &s->vals[i];
  }
  return NULL;
}
