/* eval.c: the evaluator — expressions, blocks and statements (values: value.c, scopes: scope.c).
 *
 * Evaluation is a recursive walk over the syntax tree, bounded by a step budget (nothing
 * hangs) and by depth limits (nothing overflows the stack). Bindings are immutable: a name is
 * defined once per scope. A failing statement reports its error and binds its names to a
 * "poisoned" value, so later uses fail quietly instead of repeating the error. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "eval_impl.h"

enum { EVAL_DEPTH_LIMIT = 1000, STRING_LIMIT = 1 << 24 };
#define LANG_MEMORY_LIMIT (256 << 20)

/* ---- errors -------------------------------------------------------------------------------- */
bool ev_error(Ev *ev, Span sp, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  diag_verror(ev->d, sp, fmt, ap);
  va_end(ap);
  return false;
}

bool ev_oom(Ev *ev) { return diag_oom(ev->d); }

static bool step(Ev *ev, Span sp) {
  if (ev->failed_step || ev->d->oom) return false;
  if (++ev->steps > ev->max_steps) {
    ev->failed_step = true;
    return ev_error(ev, sp, "evaluation step limit (%ld) exceeded", ev->max_steps);
  }
  if ((ev->steps & 255) == 0 && ev->a->total > LANG_MEMORY_LIMIT) {
    ev->failed_step = true;
    return ev_error(ev, sp, "the study uses too much memory (limit %d MB)", LANG_MEMORY_LIMIT >> 20);
  }
  return true;
}

/* ---- arithmetic ---------------------------------------------------------------------------- */
static bool same_du(const UnitSpec *a, const UnitSpec *b) {
  return a == b || (a && b && !strcmp(a->text, b->text));
}

static bool is_plain(Value v) { return v.kind == V_NUM && dim_zero(v.dim) && !v.u.du; }

static const char *op_verb(int op) {
  switch (op) {
  case TOK_PLUS: return "add";
  case TOK_MINUS: return "subtract";
  default: return "compare";
  }
}

static bool dim_mismatch(Ev *ev, int op, HlDim a, HlDim b, Span sp) {
  char x[96], y[96];
  dim_describe(a, x, sizeof x);
  dim_describe(b, y, sizeof y);
  if (op == TOK_MINUS) return ev_error(ev, sp, "cannot subtract %s from %s", y, x);
  return ev_error(ev, sp, "cannot %s %s and %s", op_verb(op), x, y);
}

static bool num_binary(Ev *ev, int op, Value a, Value b, Span sp, Value *out) {
  bool of = false;
  switch (op) {
  case TOK_PLUS:
  case TOK_MINUS:
    if (!dim_eq(a.dim, b.dim)) return dim_mismatch(ev, op, a.dim, b.dim, sp);
    *out = v_num(op == TOK_PLUS ? a.num + b.num : a.num - b.num, a.dim,
                 same_du(a.u.du, b.u.du) ? a.u.du : (is_plain(b) ? a.u.du : (is_plain(a) ? b.u.du : NULL)));
    return true;
  case TOK_STAR:
    *out = v_num(a.num * b.num, dim_add(a.dim, b.dim, &of), is_plain(b) ? a.u.du : is_plain(a) ? b.u.du : NULL);
    break;
  case TOK_SLASH:
    if (b.num == 0) return ev_error(ev, sp, "division by zero");
    *out = v_num(a.num / b.num, dim_sub(a.dim, b.dim, &of), is_plain(b) ? a.u.du : NULL);
    break;
  case TOK_CARET: {
    if (!dim_zero(b.dim)) {
      char y[96];
      return ev_error(ev, sp, "an exponent must be a plain number, found %s", dim_describe(b.dim, y, sizeof y));
    }
    HlDim d = a.dim;
    if (!dim_zero(a.dim)) {
      if (b.num != floor(b.num)) {
        double twice = b.num * 2;
        bool even = true;
        for (int i = 0; i < HL_NDIM; i++)
          if (a.dim.e[i] % 2) even = false;
        if (twice != floor(twice) || !even || fabs(twice) > 200)
          return ev_error(ev, sp, "a quantity with a unit can only be raised to a whole power (or ^0.5 of an even dimension)");
        HlDim h;
        for (int i = 0; i < HL_NDIM; i++) h.e[i] = (int8_t)(a.dim.e[i] / 2);
        d = dim_scale(h, (int)twice, &of);
      } else {
        if (fabs(b.num) > 100) return ev_error(ev, sp, "unit power too large");
        d = dim_scale(a.dim, (int)b.num, &of);
      }
    }
    double r = pow(a.num, b.num);
    if (isnan(r)) return ev_error(ev, sp, "'^' has no real result here");
    *out = v_num(r, d, NULL);
    break;
  }
  default: {
    if (!dim_eq(a.dim, b.dim)) return dim_mismatch(ev, op, a.dim, b.dim, sp);
    bool r;
    switch (op) {
    case TOK_LT: r = a.num < b.num; break;
    case TOK_LE: r = a.num <= b.num; break;
    case TOK_GT: r = a.num > b.num; break;
    case TOK_GE: r = a.num >= b.num; break;
    case TOK_EQ: r = a.num == b.num; break;
    default: r = a.num != b.num; break;
    }
    *out = v_bool(r);
    return true;
  }
  }
  if (of) return ev_error(ev, sp, "unit power too large");
  if (isinf(out->num) && !isinf(a.num) && !isinf(b.num)) return ev_error(ev, sp, "number too large");
  return true;
}

static const char *op_text(int op) { return lex_tok_name((TokType)op); }

static bool binary(Ev *ev, int op, Value a, Value b, Span sp, Value *out) {
  if (a.kind == V_EXPR || b.kind == V_EXPR) return ev_binary_sym(ev, op, a, b, sp, out);
  if (a.kind == V_NUM && b.kind == V_NUM) return num_binary(ev, op, a, b, sp, out);
  if (op == TOK_EQ || op == TOK_NE) {
    bool eq = v_equal(a, b);
    *out = v_bool(op == TOK_EQ ? eq : !eq);
    return true;
  }
  if (op == TOK_PLUS && a.kind == V_STR && b.kind == V_STR) {
    if ((size_t)a.u.str.len + b.u.str.len > STRING_LIMIT) return ev_error(ev, sp, "string too long (limit %d bytes)", STRING_LIMIT);
    char *s = arena_alloc(ev->a, (size_t)a.u.str.len + b.u.str.len + 1);
    if (!s) return ev_oom(ev);
    memcpy(s, a.u.str.s, a.u.str.len);
    memcpy(s + a.u.str.len, b.u.str.s, b.u.str.len);
    s[a.u.str.len + b.u.str.len] = '\0';
    *out = v_str(s, a.u.str.len + b.u.str.len);
    return true;
  }
  if (op == TOK_PLUS && a.kind == V_LIST && b.kind == V_LIST) {
    if ((uint64_t)a.u.l->n + b.u.l->n > 10000000) return ev_error(ev, sp, "list too long (limit 10000000 items)");
    ev->steps += a.u.l->n + b.u.l->n;
    List *l = arena_alloc(ev->a, sizeof *l);
    uint32_t n = a.u.l->n + b.u.l->n;
    Value *v = l ? arena_alloc(ev->a, (n ? n : 1) * sizeof *v) : NULL;
    if (!v) return ev_oom(ev);
    memcpy(v, a.u.l->v, a.u.l->n * sizeof *v);
    memcpy(v + a.u.l->n, b.u.l->v, b.u.l->n * sizeof *v);
    l->n = n;
    l->v = v;
    out->kind = V_LIST;
    out->u.l = l;
    return true;
  }
  if ((op >= TOK_LT && op <= TOK_GE) && a.kind == V_STR && b.kind == V_STR) {
    size_t n = a.u.str.len < b.u.str.len ? a.u.str.len : b.u.str.len;
    int c = memcmp(a.u.str.s, b.u.str.s, n);
    if (!c) c = (a.u.str.len > b.u.str.len) - (a.u.str.len < b.u.str.len);
    *out = v_bool(op == TOK_LT ? c < 0 : op == TOK_LE ? c <= 0 : op == TOK_GT ? c > 0 : c >= 0);
    return true;
  }
  char x[96], y[96];
  return ev_error(ev, sp, "cannot apply %s to %s and %s", op_text(op), v_describe(a, x, sizeof x), v_describe(b, y, sizeof y));
}

/* ---- expressions --------------------------------------------------------------------------- */
static bool eval_body(Ev *ev, Scope *outer, const Node *owner, Rec *rec, bool report);

static bool eval_string(Ev *ev, Scope *s, const Node *n, Value *out) {
  if (n->n == 1 && n->items[0]->kind == N_STRPART) {
    *out = v_str(n->items[0]->str, (uint32_t)n->items[0]->len);
    return true;
  }
  VText t = {0};
  t.budget = STRING_LIMIT;
  bool ok = true;
  for (uint32_t i = 0; i < n->n && ok; i++) {
    const Node *part = n->items[i];
    if (part->kind == N_STRPART) {
      v_text_put(&t, part->str, part->len);
      continue;
    }
    Value v;
    if (!ev_eval(ev, s, part, &v)) {
      ok = false;
      break;
    }
    size_t len;
    char *txt = v_to_text(ev, v, &len);
    if (!txt) ok = ev_oom(ev);
    else v_text_put(&t, txt, len);
  }
  if (ok && t.fail) ok = t.budget < 0 ? ev_error(ev, n->span, "string too long (limit %d bytes)", STRING_LIMIT) : ev_oom(ev);
  if (ok) {
    char *r = arena_strndup(ev->a, t.p ? t.p : "", t.n);
    if (!r) ok = ev_oom(ev);
    else *out = v_str(r, (uint32_t)t.n);
  }
  hl_free(t.p);
  return ok;
}

static bool make_list(Ev *ev, uint32_t n, Value *out) {
  List *l = arena_alloc(ev->a, sizeof *l);
  Value *v = l ? arena_alloc(ev->a, (n ? n : 1) * sizeof *v) : NULL;
  if (!v) return ev_oom(ev);
  l->n = n;
  l->v = v;
  memset(out, 0, sizeof *out);
  out->kind = V_LIST;
  out->u.l = l;
  return true;
}

static bool as_bool(Ev *ev, Value v, Span sp, const char *what, bool *b) {
  if (v.kind != V_BOOL) {
    char x[96];
    return ev_error(ev, sp, "expected a boolean (true or false) %s, found %s", what, v_describe(v, x, sizeof x));
  }
  *b = v.num != 0;
  return true;
}

static bool eval_comprehension(Ev *ev, Scope *s, const Node *n, Value *out) {
  Value it;
  if (!ev_eval(ev, s, n->b, &it)) return false;
  if (it.kind != V_LIST) {
    char x[96];
    if (it.kind == V_SET)
      return ev_error(ev, n->b->span, "cannot list the symbolic set '%s'; use sum(x in %s: ...)", plan_set_name((HlSetKind)it.u.set), plan_set_name((HlSetKind)it.u.set));
    return ev_error(ev, n->b->span, "expected a list after 'in', found %s", v_describe(it, x, sizeof x));
  }
  Value res;
  if (!make_list(ev, it.u.l->n, &res)) return false;
  uint32_t k = 0;
  for (uint32_t i = 0; i < it.u.l->n; i++) {
    Scope *is = scope_new(ev, s, 1);
    if (!is || !scope_define(ev, is, n->name, it.u.l->v[i], n->span)) return is ? false : ev_oom(ev);
    if (n->c) {
      Value c;
      bool keep = false;
      if (!ev_eval(ev, is, n->c, &c) || !as_bool(ev, c, n->c->span, "after 'if'", &keep)) return false;
      if (!keep) {
        scope_release(ev, is);
        continue;
      }
    }
    if (!ev_eval(ev, is, n->a, &res.u.l->v[k])) return false;
    k++;
    scope_release(ev, is);
  }
  res.u.l->n = k;
  *out = res;
  return true;
}

/* sum(x in SET: body): symbolic over a model set, unrolled over a list */
static bool eval_sum(Ev *ev, Scope *s, const Node *n, Value *out) {
  Value set;
  if (!ev_eval(ev, s, n->a, &set)) return false;
  Scope *is = scope_new(ev, s, 1);
  if (!is) return ev_oom(ev);
  if (set.kind == V_SET) {
    if (!ev->in_problem)
      return ev_error(ev, n->a->span, "'%s' is a set of model quantities: use sum(x in %s: ...) inside a problem block",
                      plan_set_name((HlSetKind)set.u.set), plan_set_name((HlSetKind)set.u.set));
    HlDim z = {{0}};
    HlExpr *ix = sym_node(ev, HL_EX_INDEX, z, n->span, 0);
    if (!ix) return false;
    ix->var = ++ev->next_var;
    ix->set = (HlSetKind)set.u.set;
    ix->var_name = n->name->s;
    Value iv;
    memset(&iv, 0, sizeof iv);
    iv.kind = V_EXPR;
    iv.u.x = ix;
    if (!scope_define(ev, is, n->name, iv, n->span)) return false;
    Value body;
    if (!ev_eval(ev, is, n->b, &body)) return false;
    HlExpr *bx;
    if (body.kind == V_NUM) bx = sym_const(ev, body.num, body.dim, n->b->span);
    else if (body.kind == V_EXPR) bx = body.u.x;
    else {
      char x[96];
      return ev_error(ev, n->b->span, "sum needs a number or a symbolic expression, found %s", v_describe(body, x, sizeof x));
    }
    if (!bx) return false;
    HlExpr *sum = sym_node(ev, HL_EX_SUM, bx->dim, n->span, 1);
    if (!sum) return false;
    sum->args[0] = bx;
    sum->var = ix->var;
    sum->set = ix->set;
    sum->var_name = ix->var_name;
    sum->height = bx->height + 1;
    memset(out, 0, sizeof *out);
    out->kind = V_EXPR;
    out->u.x = sum;
    return true;
  }
  if (set.kind != V_LIST) {
    char x[96];
    return ev_error(ev, n->a->span, "sum needs a list or a model set (muscles, coordinates, ...), found %s", v_describe(set, x, sizeof x));
  }
  /* unrolled: numbers are added as they come; once a term is symbolic, the terms become one
   * n-ary sum node (a long list must not make a deep tree) */
  Value acc = v_plain(0);
  uint32_t nl = set.u.l->n;
  const HlExpr **terms = NULL;
  uint32_t nt = 0;
  for (uint32_t i = 0; i < nl; i++) {
    Scope *es = scope_new(ev, s, 1);
    if (!es) return ev_oom(ev);
    if (!scope_define(ev, es, n->name, set.u.l->v[i], n->span)) return false;
    Value term;
    if (!ev_eval(ev, es, n->b, &term)) return false;
    scope_release(ev, es);
    if (!terms && term.kind == V_EXPR && i > 0) {
      terms = arena_alloc(ev->a, nl * sizeof *terms);
      if (!terms) return ev_oom(ev);
      if (acc.kind != V_NUM && acc.kind != V_EXPR) {
        char x[96];
        return ev_error(ev, n->b->span, "sum needs numbers or symbolic expressions, found %s", v_describe(acc, x, sizeof x));
      }
      terms[nt] = acc.kind == V_EXPR ? acc.u.x : sym_const(ev, acc.num, acc.dim, n->b->span);
      if (!terms[nt++]) return false;
    }
    if (terms) {
      const HlExpr *tx = term.kind == V_EXPR ? term.u.x : term.kind == V_NUM ? sym_const(ev, term.num, term.dim, n->b->span) : NULL;
      if (!tx) {
        char x[96];
        return term.kind == V_NUM ? false : ev_error(ev, n->b->span, "sum needs numbers or symbolic expressions, found %s", v_describe(term, x, sizeof x));
      }
      if (!dim_eq(tx->dim, terms[0]->dim)) return dim_mismatch(ev, TOK_PLUS, terms[0]->dim, tx->dim, n->b->span);
      terms[nt++] = tx;
    } else if (i == 0) {
      acc = term;
    } else if (!binary(ev, TOK_PLUS, acc, term, n->b->span, &acc)) {
      return false;
    }
  }
  if (terms) {
    HlExpr *sum = sym_node(ev, HL_EX_ADDN, terms[0]->dim, n->span, nt);
    if (!sum) return false;
    uint32_t h = 0;
    for (uint32_t i = 0; i < nt; i++) {
      sum->args[i] = terms[i];
      if (terms[i]->height > h) h = terms[i]->height;
    }
    sum->height = h + 1;
    memset(out, 0, sizeof *out);
    out->kind = V_EXPR;
    out->u.x = sum;
    return true;
  }
  *out = acc;
  return true;
}

static bool eval_call(Ev *ev, Scope *s, const Node *n, Value *out) {
  Value fn;
  if (!ev_eval(ev, s, n->a, &fn)) return false;
  Value small_args[8];
  Span small_spans[8];
  Value *args = small_args;
  Span *spans = small_spans;
  if (n->n > 8) {
    args = arena_alloc(ev->a, n->n * sizeof *args);
    spans = arena_alloc(ev->a, n->n * sizeof *spans);
    if (!args || !spans) return ev_oom(ev);
  }
  for (uint32_t i = 0; i < n->n; i++) {
    if (!ev_eval(ev, s, n->items[i], &args[i])) return false;
    spans[i] = n->items[i]->span;
  }
  if (fn.kind == V_BUILTIN) return bi_call(ev, fn.u.bi, n, args, n->names, spans, n->n, out);
  if (fn.kind != V_FN) {
    char x[96];
    return ev_error(ev, n->a->span, "cannot call %s", v_describe(fn, x, sizeof x));
  }
  const Closure *c = fn.u.f;
  const Node *def = c->def;
  const char *fname = c->name ? c->name->s : "function";
  Scope *fs = scope_new(ev, c->env, def->nnames);
  if (!fs) return ev_oom(ev);
  uint32_t npos = 0;
  for (uint32_t i = 0; i < n->n; i++)
    if (!n->names[i]) npos++;
  if (npos > def->nnames)
    return ev_error(ev, n->span, "'%s' takes %u argument%s, %u given", fname, def->nnames, def->nnames == 1 ? "" : "s", npos);
  for (uint32_t i = 0; i < n->n; i++) {
    if (!n->names[i]) continue;
    bool found = false;
    for (uint32_t j = 0; j < def->nnames; j++)
      if (def->names[j] == n->names[i]) found = true;
    if (!found) return ev_error(ev, spans[i], "'%s' has no parameter '%s'", fname, n->names[i]->s);
  }
  for (uint32_t j = 0; j < def->nnames; j++) {
    Value v;
    bool have = false;
    if (j < npos) {
      uint32_t k = 0;
      for (uint32_t i = 0; i < n->n; i++)
        if (!n->names[i] && k++ == j) {
          v = args[i];
          have = true;
        }
    }
    for (uint32_t i = 0; i < n->n; i++)
      if (n->names[i] == def->names[j]) {
        if (have) return ev_error(ev, spans[i], "argument '%s' of '%s' is given twice", def->names[j]->s, fname);
        v = args[i];
        have = true;
      }
    if (!have) {
      if (!def->items[j])
        return ev_error(ev, n->span, "missing argument '%s' in call to '%s'", def->names[j]->s, fname);
      if (!ev_eval(ev, fs, def->items[j], &v)) return false;
    }
    if (!scope_define(ev, fs, def->names[j], v, n->span)) return false;
  }
  ev->depth += 2; /* a call costs more stack than a plain node */
  bool ok;
  if (++ev->calls > ev->max_depth) {
    ok = ev_error(ev, n->span, "call depth limit (%d) exceeded (unbounded recursion?)", ev->max_depth);
  } else {
    ok = ev_eval(ev, fs, def->a, out);
  }
  ev->calls--;
  if (ok) scope_release(ev, fs);
  ev->depth -= 2;
  return ok;
}

bool ev_call(Ev *ev, Value fn, const Value *args, uint32_t nargs, Span sp, Value *out) {
  if (fn.kind == V_BUILTIN) {
    Name *names[8] = {0};
    Span spans[8];
    Value a[8];
    if (nargs > 8) return ev_error(ev, sp, "too many arguments");
    for (uint32_t i = 0; i < nargs; i++) {
      spans[i] = sp;
      a[i] = args[i];
    }
    return bi_call(ev, fn.u.bi, NULL, a, names, spans, nargs, out);
  }
  if (fn.kind != V_FN) {
    char x[96];
    return ev_error(ev, sp, "expected a function, found %s", v_describe(fn, x, sizeof x));
  }
  const Closure *c = fn.u.f;
  const Node *def = c->def;
  const char *fname = c->name ? c->name->s : "function";
  Scope *fs = scope_new(ev, c->env, def->nnames);
  if (!fs) return ev_oom(ev);
  for (uint32_t j = 0; j < def->nnames; j++) {
    Value v;
    if (j < nargs) v = args[j];
    else if (def->items[j]) {
      if (!ev_eval(ev, fs, def->items[j], &v)) return false;
    } else
      return ev_error(ev, sp, "'%s' needs %u argument%s here, %u given", fname, def->nnames, def->nnames == 1 ? "" : "s", nargs);
    if (!scope_define(ev, fs, def->names[j], v, sp)) return false;
  }
  if (nargs > def->nnames)
    return ev_error(ev, sp, "'%s' takes %u argument%s, %u given", fname, def->nnames, def->nnames == 1 ? "" : "s", nargs);
  ev->depth += 2;
  bool ok;
  if (++ev->calls > ev->max_depth)
    ok = ev_error(ev, sp, "call depth limit (%d) exceeded (unbounded recursion?)", ev->max_depth);
  else
    ok = ev_eval(ev, fs, def->a, out);
  ev->calls--;
  if (ok) scope_release(ev, fs);
  ev->depth -= 2;
  return ok;
}

static bool unknown_name(Ev *ev, const Node *n) {
  if (n->name->len > 60) return ev_error(ev, n->span, "unknown name '%.60s...'", n->name->s);
  if (n->name->unit)
    return ev_error(ev, n->span, "unknown name '%s' ('%s' is a unit: write it right after a number, as in 1 %s)", n->name->s, n->name->s, n->name->s);
  return ev_error(ev, n->span, "unknown name '%s'", n->name->s);
}

static bool eval_field_access(Ev *ev, Scope *s, const Node *n, Value *out) {
  Value r;
  if (!ev_eval(ev, s, n->a, &r)) return false;
  if (r.kind != V_REC) {
    char x[96];
    return ev_error(ev, n->opspan, "cannot take field '%s' of %s", n->name->s, v_describe(r, x, sizeof x));
  }
  Value *v = rec_get(r.u.r, n->name);
  if (!v) {
    char list[200] = "";
    size_t k = 0;
    for (uint32_t i = 0; i < r.u.r->n && i < 8; i++) {
      int w = snprintf(list + k, sizeof list - k, "%s%s", i ? ", " : "", r.u.r->keys[i]->s);
      if (w < 0 || (size_t)w >= sizeof list - k) break;
      k += (size_t)w;
    }
    if (r.u.r->n > 8 && k + 5 < sizeof list) strcat(list, ", ...");
    const char *what = r.u.r->kind ? v_block_words[r.u.r->kind] : r.u.r->tag ? r.u.r->tag : "record";
    if (r.u.r->n == 0) return ev_error(ev, n->opspan, "%s has no field '%s' (it has no fields)", what, n->name->s);
    return ev_error(ev, n->opspan, "%s has no field '%s' (fields: %s)", what, n->name->s, list);
  }
  if (v_is_poison(*v)) return false;
  *out = *v;
  return true;
}

static bool eval_index(Ev *ev, Scope *s, const Node *n, Value *out) {
  Value c, i;
  if (!ev_eval(ev, s, n->a, &c) || !ev_eval(ev, s, n->b, &i)) return false;
  if (c.kind == V_REC && i.kind == V_STR) {
    Name *k = intern(ev->in, i.u.str.s, i.u.str.len);
    if (!k) return ev_oom(ev);
    Value *v = rec_get(c.u.r, k);
    if (!v) return ev_error(ev, n->b->span, "record has no field '%.*s'", (int)(i.u.str.len > 60 ? 60 : i.u.str.len), i.u.str.s);
    *out = *v;
    return !v_is_poison(*v);
  }
  if (c.kind != V_LIST && c.kind != V_STR) {
    char x[96];
    return ev_error(ev, n->opspan, "cannot index %s", v_describe(c, x, sizeof x));
  }
  if (!is_plain(i) || i.num != floor(i.num)) {
    char x[96];
    if (is_plain(i)) {
      lang_fmt_num(i.num, x, sizeof x);
      return ev_error(ev, n->b->span, "an index must be a whole number, found %s", x);
    }
    return ev_error(ev, n->b->span, "an index must be a whole number, found %s", v_describe(i, x, sizeof x));
  }
  double len = c.kind == V_LIST ? c.u.l->n : c.u.str.len;
  if (i.num < 0 || i.num >= len)
    return ev_error(ev, n->b->span, "index %.0f out of range (%s has %.0f item%s; the first is [0])", i.num,
                    c.kind == V_LIST ? "the list" : "the string", len, len == 1 ? "" : "s");
  if (c.kind == V_LIST) *out = c.u.l->v[(uint32_t)i.num];
  else *out = v_str(c.u.str.s + (uint32_t)i.num, 1);
  return true;
}

static bool eval_convert(Ev *ev, Scope *s, const Node *n, Value *out) {
  Value v;
  if (!ev_eval(ev, s, n->a, &v)) return false;
  if (v.kind != V_NUM) {
    char x[96];
    return ev_error(ev, n->opspan, "'in %s' converts numbers, found %s", n->unit->text, v_describe(v, x, sizeof x));
  }
  if (!dim_eq(v.dim, n->unit->dim)) {
    char x[96], y[96];
    return ev_error(ev, n->opspan, "cannot convert %s to %s", dim_describe(v.dim, x, sizeof x), dim_describe(n->unit->dim, y, sizeof y));
  }
  *out = v_num(v.num, v.dim, n->unit);
  return true;
}

/* A left-deep chain a + b + c + ... (a long line of terms) is evaluated iteratively, left to
 * right as the recursive walk would, so its length does not cost stack. */
static bool eval_chain(Ev *ev, Scope *s, const Node *n, Value *out) {
  const Node *small[32];
  const Node **spine = small;
  size_t cap = 32, k = 0;
  const Node *cur = n;
  while (cur->kind == N_BINARY && cur->op != TOK_AND && cur->op != TOK_OR) {
    if (k == cap) {
      const Node **bigger = arena_alloc(ev->a, cap * 2 * sizeof *bigger);
      if (!bigger) return ev_oom(ev);
      memcpy(bigger, spine, k * sizeof *bigger);
      spine = bigger;
      cap *= 2;
    }
    spine[k++] = cur;
    cur = cur->a;
  }
  Value acc;
  if (!ev_eval(ev, s, cur, &acc)) return false;
  while (k > 0) {
    const Node *b = spine[--k];
    Value rhs;
    if (!step(ev, b->span) || !ev_eval(ev, s, b->b, &rhs) || !binary(ev, b->op, acc, rhs, b->opspan, &acc)) return false;
  }
  *out = acc;
  return true;
}

bool ev_eval(Ev *ev, Scope *s, const Node *n, Value *out) {
  if (!step(ev, n->span)) return false;
  if (++ev->depth > EVAL_DEPTH_LIMIT) {
    ev->depth--;
    return ev_error(ev, n->span, "nesting too deep (limit %d)", EVAL_DEPTH_LIMIT);
  }
  bool ok = true;
  switch (n->kind) {
  case N_NUM:
    if (n->unit) *out = v_num(n->num * n->unit->factor, n->unit->dim, n->unit);
    else *out = v_plain(n->num);
    break;
  case N_BOOL: *out = v_bool(n->num != 0); break;
  case N_STR: ok = eval_string(ev, s, n, out); break;
  case N_NAME: {
    Value *v = scope_lookup(s, n->name);
    if (!v) ok = unknown_name(ev, n);
    else if (v_is_poison(*v)) ok = false;
    else *out = *v;
    break;
  }
  case N_LIST:
    ok = make_list(ev, n->n, out);
    for (uint32_t i = 0; ok && i < n->n; i++) ok = ev_eval(ev, s, n->items[i], &out->u.l->v[i]);
    break;
  case N_COMPREH: ok = eval_comprehension(ev, s, n, out); break;
  case N_RECORD: {
    Rec *r = rec_new(ev, n->n);
    if (!r) {
      ok = ev_oom(ev);
      break;
    }
    r->decl = n->span;
    ok = eval_body(ev, s, n, r, false);
    memset(out, 0, sizeof *out);
    out->kind = V_REC;
    out->u.r = r;
    break;
  }
  case N_CALL: ok = eval_call(ev, s, n, out); break;
  case N_INDEX: ok = eval_index(ev, s, n, out); break;
  case N_FIELD: ok = eval_field_access(ev, s, n, out); break;
  case N_UNARY: {
    Value v;
    if (!(ok = ev_eval(ev, s, n->a, &v))) break;
    if (n->op == TOK_NOT) {
      bool b = false;
      if ((ok = as_bool(ev, v, n->a->span, "after 'not'", &b))) *out = v_bool(!b);
    } else if (v.kind == V_NUM) {
      *out = v;
      out->num = -v.num;
    } else if (v.kind == V_EXPR) {
      ok = ev_binary_sym(ev, TOK_MINUS, v_plain(0), v, n->opspan, out);
    } else {
      char x[96];
      ok = ev_error(ev, n->opspan, "cannot negate %s", v_describe(v, x, sizeof x));
    }
    break;
  }
  case N_BINARY: {
    Value a, b;
    if (n->op == TOK_AND || n->op == TOK_OR) {
      bool x = false, y = false;
      if (!(ok = ev_eval(ev, s, n->a, &a) && as_bool(ev, a, n->a->span, n->op == TOK_AND ? "before 'and'" : "before 'or'", &x))) break;
      if ((n->op == TOK_AND && !x) || (n->op == TOK_OR && x)) {
        *out = v_bool(x);
        break;
      }
      if ((ok = ev_eval(ev, s, n->b, &b) && as_bool(ev, b, n->b->span, n->op == TOK_AND ? "after 'and'" : "after 'or'", &y))) *out = v_bool(y);
      break;
    }
    if (n->a->kind == N_BINARY && n->a->op != TOK_AND && n->a->op != TOK_OR) {
      ok = eval_chain(ev, s, n, out);
      break;
    }
    ok = ev_eval(ev, s, n->a, &a) && ev_eval(ev, s, n->b, &b) && binary(ev, n->op, a, b, n->opspan, out);
    break;
  }
  case N_IF: {
    Value c;
    bool b = false;
    ok = ev_eval(ev, s, n->a, &c) && as_bool(ev, c, n->a->span, "after 'if'", &b) && ev_eval(ev, s, b ? n->b : n->c, out);
    break;
  }
  case N_LAMBDA: {
    Closure *c = arena_alloc(ev->a, sizeof *c);
    if (!c) {
      ok = ev_oom(ev);
      break;
    }
    c->def = n;
    c->env = s;
    c->name = NULL;
    scope_capture(s);
    memset(out, 0, sizeof *out);
    out->kind = V_FN;
    out->u.f = c;
    break;
  }
  case N_CONVERT: ok = eval_convert(ev, s, n, out); break;
  case N_SUM: ok = eval_sum(ev, s, n, out); break;
  default: ok = ev_error(ev, n->span, "this statement is not an expression");
  }
  ev->depth--;
  return ok;
}

/* ---- blocks and records ---------------------------------------------------------------------- */
/* Set rec.path[0].path[1]... = v, copying nested records on the way (they may be shared). */
static bool set_path(Ev *ev, Rec *rec, Name **path, uint32_t n, Value v, Span sp, Span pathsp) {
  if (n == 1) return rec_put(ev, rec, path[0], v, sp) || ev_oom(ev);
  Value *cur = rec_get(rec, path[0]);
  Rec *child;
  if (!cur) {
    child = rec_new(ev, 4);
    if (!child) return ev_oom(ev);
    child->decl = sp;
  } else if (cur->kind == V_REC) {
    child = rec_copy(ev, cur->u.r);
    if (!child) return ev_oom(ev);
    /* a changed helper record or block is no longer what its builtin or declaration checked */
    child->tag = NULL;
    child->kind = 0;
  } else {
    if (v_is_poison(*cur)) return false;
    char x[96];
    return ev_error(ev, pathsp, "cannot set a field inside '%s': it is %s, not a record", path[0]->s, v_describe(*cur, x, sizeof x));
  }
  if (!set_path(ev, child, path + 1, n - 1, v, sp, pathsp)) return false;
  Value cv;
  memset(&cv, 0, sizeof cv);
  cv.kind = V_REC;
  cv.u.r = child;
  Span keep = cur ? rec->spans[rec_find(rec, path[0])] : sp;
  return rec_put(ev, rec, path[0], cv, keep) || ev_oom(ev);
}

static bool same_path(const Node *a, const Node *b) {
  if (a->nnames != b->nnames) return false;
  for (uint32_t i = 0; i < a->nnames; i++)
    if (a->names[i] != b->names[i]) return false;
  return true;
}

static bool is_prefix(const Node *a, const Node *b) { /* a is a proper prefix of b */
  if (a->nnames >= b->nnames) return false;
  for (uint32_t i = 0; i < a->nnames; i++)
    if (a->names[i] != b->names[i]) return false;
  return true;
}

static bool eval_directive(Ev *ev, Scope *s, const Node *it, Rec *rec);

/* Evaluate the items of a block or record literal into rec (which may hold inherited fields). */
static bool eval_body(Ev *ev, Scope *outer, const Node *owner, Rec *rec, bool report) {
  Scope *bs = scope_new(ev, outer, 4);
  if (!bs) return ev_oom(ev);
  bs->fields = rec;
  bool ok = true;
  for (uint32_t i = 0; i < owner->n; i++) {
    const Node *it = owner->items[i];
    if (ev->failed_step || ev->d->stopped || ev->d->oom) return false;
    switch (it->kind) {
    case S_LET: {
      Value v;
      if (!ev_eval(ev, bs, it->a, &v)) {
        ok = false;
        v = v_poison();
      }
      if (!scope_define(ev, bs, it->name, v, it->opspan)) ok = false;
      break;
    }
    case S_FN: {
      Closure *c = arena_alloc(ev->a, sizeof *c);
      if (!c) return ev_oom(ev);
      c->def = it;
      c->env = bs;
      c->name = it->name;
      scope_capture(bs);
      Value v;
      memset(&v, 0, sizeof v);
      v.kind = V_FN;
      v.u.f = c;
      if (!scope_define(ev, bs, it->name, v, it->opspan)) ok = false;
      break;
    }
    case S_FIELD: {
      bool dup = false;
      for (uint32_t j = 0; j < i && !dup; j++) {
        const Node *prev = owner->items[j];
        if (prev->kind == S_FIELD && (same_path(prev, it) || is_prefix(it, prev))) {
          int line, col;
          diag_loc(prev->span, &line, &col);
          char path[200] = "";
          for (uint32_t k = 0; k < it->nnames; k++) {
            strncat(path, k ? "." : "", sizeof path - strlen(path) - 1);
            strncat(path, it->names[k]->s, sizeof path - strlen(path) - 1);
          }
          ok = ev_error(ev, it->opspan, "field '%s' is set twice (first at line %d)", path, line);
          dup = true;
        }
      }
      if (dup) break;
      Value v;
      if (!ev_eval(ev, bs, it->a, &v)) {
        ok = false;
        v = v_poison();
        if (it->nnames == 1) rec_put(ev, rec, it->names[0], v, it->a->span);
        break;
      }
      if (!set_path(ev, rec, it->names, it->nnames, v, it->a->span, it->opspan)) ok = false;
      break;
    }
    case S_DIRECTIVE:
      if (!report) {
        ok = ev_error(ev, it->span, "expected '=' after the field name '%s' ('%s' lines belong in report blocks)", it->name->s, it->name->s);
        break;
      }
      if (!eval_directive(ev, bs, it, rec)) ok = false;
      break;
    default: ok = ev_error(ev, it->span, "this cannot appear inside a block");
    }
  }
  return ok;
}

/* report directive -> record {kind, what, args, by} appended to the block's `directives` */
static bool directive_word(Ev *ev, Scope *s, const Node *x, Value *out) {
  if (x->kind == N_NAME) {
    Value *v = scope_lookup(s, x->name);
    if (v && v->kind == V_REC && v->u.r->kind && v->u.r->name) {
      *out = v_str(v->u.r->name, (uint32_t)strlen(v->u.r->name));
      return true;
    }
    if (!v || v->kind == V_BUILTIN || v->kind == V_SET) {
      *out = v_str(x->name->s, x->name->len);
      return true;
    }
  }
  return ev_eval(ev, s, x, out);
}

static bool eval_directive(Ev *ev, Scope *s, const Node *it, Rec *rec) {
  Rec *d = rec_new(ev, 4);
  if (!d) return ev_oom(ev);
  d->tag = "directive";
  d->decl = it->span;
  Name *k_kind = intern(ev->in, "kind", 4), *k_what = intern(ev->in, "what", 4);
  Name *k_args = intern(ev->in, "args", 4), *k_by = intern(ev->in, "by", 2);
  if (!k_kind || !k_what || !k_args || !k_by) return ev_oom(ev);
  if (!rec_put(ev, d, k_kind, v_str(it->name->s, it->name->len), it->span)) return ev_oom(ev);
  const Node *x = it->a;
  Value what, args;
  if (x->kind == N_CALL && x->a->kind == N_NAME) {
    what = v_str(x->a->name->s, x->a->name->len);
    if (!make_list(ev, x->n, &args)) return false;
    for (uint32_t i = 0; i < x->n; i++)
      if (!directive_word(ev, s, x->items[i], &args.u.l->v[i])) return false;
  } else {
    if (!directive_word(ev, s, x, &what)) return false;
    if (!make_list(ev, 0, &args)) return false;
  }
  if (!rec_put(ev, d, k_what, what, x->span) || !rec_put(ev, d, k_args, args, x->span)) return ev_oom(ev);
  if (it->b && !rec_put(ev, d, k_by, v_str(it->b->name->s, it->b->name->len), it->b->span)) return ev_oom(ev);
  /* append to the directives list (copying: the list may be inherited) */
  Value *cur = rec_get(rec, ev->n_directives);
  uint32_t n0 = cur && cur->kind == V_LIST ? cur->u.l->n : 0;
  Value nl;
  if (!make_list(ev, n0 + 1, &nl)) return false;
  if (n0) memcpy(nl.u.l->v, cur->u.l->v, n0 * sizeof(Value));
  memset(&nl.u.l->v[n0], 0, sizeof(Value));
  nl.u.l->v[n0].kind = V_REC;
  nl.u.l->v[n0].u.r = d;
  return rec_put(ev, rec, ev->n_directives, nl, it->span) || ev_oom(ev);
}

static bool add_decl(Ev *ev, Rec *r, Span sp) {
  if (ev->ndecls == ev->capdecls) {
    uint32_t cap = ev->capdecls ? ev->capdecls * 2 : 16;
    Decl *d = arena_alloc(ev->a, cap * sizeof *d);
    if (!d) return ev_oom(ev);
    if (ev->ndecls) memcpy(d, ev->decls, ev->ndecls * sizeof *d);
    ev->decls = d;
    ev->capdecls = cap;
  }
  ev->decls[ev->ndecls].rec = r;
  ev->decls[ev->ndecls].span = sp;
  ev->ndecls++;
  return true;
}

static bool eval_block(Ev *ev, Scope *s, const Node *n) {
  Rec *r = NULL;
  bool ok = true;
  const char *name = NULL;
  if (n->name) name = n->name->s;
  else {
    Value nv;
    if (!ev_eval(ev, s, n->c, &nv)) ok = false;
    else name = nv.u.str.s;
  }
  if (n->a) {
    Value base;
    if (!ev_eval(ev, s, n->a, &base)) ok = false;
    else if (base.kind != V_REC || base.u.r->kind != n->op) {
      char x[96];
      ok = ev_error(ev, n->a->span, "a %s can only extend a %s block, but this is %s", v_block_words[n->op], v_block_words[n->op], v_describe(base, x, sizeof x));
    } else if (!(r = rec_copy(ev, base.u.r))) {
      return ev_oom(ev);
    }
  }
  if (!r && !(r = rec_new(ev, n->n))) return ev_oom(ev);
  r->kind = n->op;
  r->name = name ? name : "?";
  r->decl = n->opspan;
  r->tag = NULL;
  if (n->op == HL_BLOCK_PROBLEM) ev->in_problem++;
  if (ok && !eval_body(ev, s, n, r, n->op == HL_BLOCK_REPORT)) ok = false;
  if (n->op == HL_BLOCK_PROBLEM) ev->in_problem--;
  Value v;
  memset(&v, 0, sizeof v);
  if (ok) {
    v.kind = V_REC;
    v.u.r = r;
  } else {
    v = v_poison();
  }
  if (n->name && !scope_define(ev, ev->module_scope, n->name, v, n->opspan)) ok = false;
  if (ok && ev->collect && !add_decl(ev, r, n->span)) ok = false;
  return ok;
}

static bool exec_stmts(Ev *ev, Scope *s, Node *const *stmts, uint32_t n, bool top);

static bool exec_stmt(Ev *ev, Scope *s, const Node *st, bool top) {
  switch (st->kind) {
  case S_LET: {
    Value v;
    bool ok = ev_eval(ev, s, st->a, &v);
    if (!ok) v = v_poison();
    return scope_define(ev, s, st->name, v, st->opspan) && ok;
  }
  case S_FN: {
    Closure *c = arena_alloc(ev->a, sizeof *c);
    if (!c) return ev_oom(ev);
    c->def = st;
    c->env = s;
    c->name = st->name;
    scope_capture(s);
    Value v;
    memset(&v, 0, sizeof v);
    v.kind = V_FN;
    v.u.f = c;
    return scope_define(ev, s, st->name, v, st->opspan);
  }
  case S_IMPORT: {
    if (!top) return ev_error(ev, st->span, "'import' is only allowed at the top level of a file");
    Value m;
    bool ok = load_import(ev, st, st->span.file, &m);
    if (!ok) m = v_poison();
    Name *alias = st->name;
    if (!alias) {
      const char *base = strrchr(st->str, '/');
      base = base ? base + 1 : st->str;
      size_t len = strlen(base);
      if (len > 6 && !strcmp(base + len - 6, ".study")) len -= 6;
      bool valid = len > 0 && !(base[0] >= '0' && base[0] <= '9');
      for (size_t i = 0; i < len; i++)
        if (!((base[i] >= 'a' && base[i] <= 'z') || (base[i] >= 'A' && base[i] <= 'Z') || base[i] == '_' || (base[i] >= '0' && base[i] <= '9'))) valid = false;
      if (!valid) return ev_error(ev, st->opspan, "cannot name this import after its file; add 'as NAME'") && false;
      alias = intern(ev->in, base, len);
      if (!alias) return ev_oom(ev);
    }
    return scope_define(ev, s, alias, m, st->name ? st->b->span : st->opspan) && ok;
  }
  case S_FOR: {
    Value it;
    if (!ev_eval(ev, s, st->a, &it)) return false;
    if (it.kind != V_LIST) {
      char x[96];
      return ev_error(ev, st->a->span, "expected a list after 'in', found %s", v_describe(it, x, sizeof x));
    }
    bool ok = true;
    for (uint32_t i = 0; i < it.u.l->n; i++) {
      Scope *is = scope_new(ev, s, 4);
      if (!is) return ev_oom(ev);
      if (!scope_define(ev, is, st->name, it.u.l->v[i], st->opspan)) return false;
      if (!exec_stmts(ev, is, st->items, st->n, false)) ok = false;
      if (ev->failed_step || ev->d->stopped || ev->d->oom) return false;
      scope_release(ev, is);
    }
    return ok;
  }
  case S_BLOCK: return eval_block(ev, s, st);
  default: return ev_error(ev, st->span, "expected a declaration");
  }
}

static bool exec_stmts(Ev *ev, Scope *s, Node *const *stmts, uint32_t n, bool top) {
  bool ok = true;
  for (uint32_t i = 0; i < n; i++) {
    if (!exec_stmt(ev, s, stmts[i], top)) ok = false;
    if (ev->failed_step || ev->d->stopped || ev->d->oom) return false;
  }
  return ok;
}

bool eval_module(Ev *ev, const SrcFile *f, const Ast *ast, Scope *scope) {
  (void)f;
  Scope *saved = ev->module_scope;
  ev->module_scope = scope;
  bool ok = exec_stmts(ev, scope, ast->stmts, ast->n, true);
  ev->module_scope = saved;
  return ok;
}
