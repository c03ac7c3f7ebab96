/* plan_value.c: plan values (HlPVal) from the evaluator's values, shared lists and records
 * converted once; reading fields of plan values by name or dotted path. */
#include <stdio.h>
#include <string.h>

#include "plan_impl.h"

static Memo *memo_slot(Pb *b, const void *key) {
  if (!b->memo) return NULL;
  size_t h = ((uintptr_t)key >> 4) * 0x9E3779B97F4A7C15ull;
  for (size_t i = h & (b->memo_cap - 1);; i = (i + 1) & (b->memo_cap - 1))
    if (!b->memo[i].key || b->memo[i].key == key) return &b->memo[i];
}

static void memo_put(Pb *b, const void *key, const HlPVal *v) {
  if (b->memo_n * 2 >= b->memo_cap) {
    size_t cap = b->memo_cap ? b->memo_cap * 2 : 1024;
    Memo *m = arena_calloc(b->ev->a, cap, sizeof *m);
    if (!m) return; /* the memo is only an optimisation */
    Memo *old = b->memo;
    size_t oc = b->memo_cap;
    b->memo = m;
    b->memo_cap = cap;
    for (size_t i = 0; i < oc; i++)
      if (old[i].key) *memo_slot(b, old[i].key) = old[i];
  }
  Memo *s = memo_slot(b, key);
  if (!s->key) b->memo_n++;
  s->key = key;
  s->val = *v;
}


const HlPVal *plan_field(const HlPVal *rec, const char *key) {
  if (!rec || rec->kind != HL_PV_REC) return NULL;
  for (size_t i = 0; i < rec->n; i++)
    if (!strcmp(rec->keys[i], key)) return &rec->items[i];
  return NULL;
}

/* The record holding the last key of a dotted path and that key's index in it, or -1. */
static long field_index(const HlPVal **rec, const char *path) {
  char key[128];
  long at = -1;
  while (*rec && *path) {
    if (at >= 0) *rec = &(*rec)->items[at];
    const char *dot = strchr(path, '.');
    size_t n = dot ? (size_t)(dot - path) : strlen(path);
    if (n >= sizeof key || (*rec)->kind != HL_PV_REC) return -1;
    memcpy(key, path, n), key[n] = 0;
    at = -1;
    for (size_t i = 0; i < (*rec)->n && at < 0; i++)
      if (!strcmp((*rec)->keys[i], key)) at = (long)i;
    if (at < 0) return -1;
    path += n + (dot != NULL);
  }
  return at;
}

const HlPVal *plan_field_path(const HlPVal *rec, const char *path) {
  long at = field_index(&rec, path);
  return at < 0 ? (*path ? NULL : rec) : &rec->items[at];
}

const HlLoc *plan_field_loc(const HlPVal *rec, const char *path) {
  long at = field_index(&rec, path);
  return at < 0 || !rec->locs ? NULL : &rec->locs[at];
}

int plan_expr_has_op(const HlExpr *e, HlExprOp op) {
  if (!e) return 0;
  if (e->op == op) return 1;
  for (uint32_t i = 0; i < e->nargs; i++)
    if (plan_expr_has_op(e->args[i], op)) return 1;
  return 0;
}


bool pb_conv_rec(Pb *b, Rec *r, HlPVal *out, int depth, bool allow_expr) {
  out->kind = HL_PV_REC;
  out->n = r->n;
  out->str = r->kind ? NULL : r->tag;
  out->items = arena_calloc(b->ev->a, r->n ? r->n : 1, sizeof *out->items);
  out->keys = arena_calloc(b->ev->a, r->n ? r->n : 1, sizeof *out->keys);
  out->locs = arena_calloc(b->ev->a, r->n ? r->n : 1, sizeof *out->locs);
  if (!out->items || !out->keys || !out->locs) return ev_oom(b->ev);
  for (uint32_t i = 0; i < r->n; i++) {
    out->keys[i] = r->keys[i]->s;
    out->locs[i] = diag_hlloc(r->spans[i]);
    if (!pb_conv(b, r->vals[i], &out->items[i], depth + 1, allow_expr, r->spans[i])) return false;
  }
  return true;
}

bool pb_conv(Pb *b, Value v, HlPVal *out, int depth, bool allow_expr, Span sp) {
  memset(out, 0, sizeof *out);
  if (--b->budget < 0 || depth > 400) return pb_error(b, sp, "value too large or too deeply nested for the plan");
  if ((b->budget & 1023) == 0 && b->ev->a->total > PLAN_MEMORY_LIMIT)
    return pb_error(b, sp, "the study plan is too large (limit %d MB)", PLAN_MEMORY_LIMIT >> 20);
  switch (v.kind) {
  case V_NUM:
    out->kind = HL_PV_NUM;
    out->num = v.num;
    out->dim = v.dim;
    out->unit = v.u.du ? v.u.du->text : NULL;
    out->unit_factor = v.u.du ? v.u.du->factor : 1;
    return true;
  case V_BOOL: out->kind = HL_PV_BOOL; out->boolean = v.num != 0; return true;
  case V_STR: out->kind = HL_PV_STR; out->str = v.u.str.s; return true;
  case V_LIST: {
    Memo *m = memo_slot(b, (const char *)v.u.l + allow_expr);
    if (m && m->key) {
      *out = m->val;
      return true;
    }
    out->kind = HL_PV_LIST;
    out->n = v.u.l->n;
    out->items = arena_calloc(b->ev->a, v.u.l->n ? v.u.l->n : 1, sizeof *out->items);
    if (!out->items) return ev_oom(b->ev);
    for (uint32_t i = 0; i < v.u.l->n; i++)
      if (!pb_conv(b, v.u.l->v[i], &out->items[i], depth + 1, allow_expr, sp)) return false;
    memo_put(b, (const char *)v.u.l + allow_expr, out);
    return true;
  }
  case V_REC:
    if (v.u.r->kind) { /* a reference to another block: keep its kind and name */
      out->kind = HL_PV_STR;
      static const char *const w[] = {"", "subject", "model", "condition", "trials", "problem", "adaptation", "report"};
      size_t n = strlen(w[v.u.r->kind]) + strlen(v.u.r->name) + 2;
      char *s = arena_alloc(b->ev->a, n);
      if (!s) return ev_oom(b->ev);
      snprintf(s, n, "%s %s", w[v.u.r->kind], v.u.r->name);
      out->str = s;
      return true;
    }
    {
      Memo *m = memo_slot(b, (const char *)v.u.r + allow_expr);
      if (m && m->key) {
        *out = m->val;
        return true;
      }
      if (!pb_conv_rec(b, v.u.r, out, depth, allow_expr)) return false;
      memo_put(b, (const char *)v.u.r + allow_expr, out);
      return true;
    }
  case V_FN:
    out->kind = HL_PV_FUNC;
    out->str = v.u.f->name ? v.u.f->name->s : "anonymous";
    return true;
  case V_BUILTIN:
    out->kind = HL_PV_FUNC;
    out->str = bi_name(v.u.bi);
    return true;
  case V_EXPR:
    if (!allow_expr)
      return pb_error(b, sp, "symbolic expressions (q, activation, integral, ...) are only allowed in problem blocks");
    out->kind = HL_PV_EXPR;
    out->expr = v.u.x;
    return true;
  case V_SET:
    if (!allow_expr) return pb_error(b, sp, "the model set '%s' is only meaningful in problem blocks", plan_set_name((HlSetKind)v.u.set));
    out->kind = HL_PV_STR;
    out->str = plan_set_name((HlSetKind)v.u.set);
    return true;
  default: return pb_error(b, sp, "internal: value without a kind");
  }
}
