/* builtins.c: predefined functions, the declaration helpers (typed records for the plan) and
 * the symbolic model quantities that problem blocks turn into expression trees. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "builtins_table.h"
#include "eval_impl.h"

enum { BI_ANY, BI_PROBLEM };
enum {
#define BI_ENUM(id, name, where) BI_##id,
  LANG_BUILTINS(BI_ENUM)
#undef BI_ENUM
  BI_COUNT
};
static const struct { const char *name; int where; } bi_table[] = {
#define BI_ROW(id, name, where) {name, where},
    LANG_BUILTINS(BI_ROW)
#undef BI_ROW
};

const char *bi_name(int id) { return id >= 0 && id < BI_COUNT ? bi_table[id].name : "?"; }

enum { EXPR_HEIGHT_LIMIT = 1000 };

/* ---- symbolic expressions ------------------------------------------------------------------ */
HlExpr *sym_node(Ev *ev, HlExprOp op, HlDim dim, Span sp, uint32_t nargs) {
  HlExpr *x = arena_calloc(ev->a, 1, sizeof *x);
  const HlExpr **args = nargs ? arena_calloc(ev->a, nargs, sizeof *args) : NULL;
  if (!x || (nargs && !args)) {
    ev_oom(ev);
    return NULL;
  }
  x->op = op;
  x->dim = dim;
  x->nargs = nargs;
  x->args = args;
  x->loc = diag_hlloc(sp);
  x->height = 1;
  return x;
}

HlExpr *sym_const(Ev *ev, double v, HlDim d, Span sp) {
  HlExpr *x = sym_node(ev, HL_EX_CONST, d, sp, 0);
  if (x) x->value = v;
  return x;
}

static bool sym_finish(Ev *ev, HlExpr *x, Span sp, Value *out) {
  uint32_t h = 0;
  for (uint32_t i = 0; i < x->nargs; i++)
    if (x->args[i]->height > h) h = x->args[i]->height;
  x->height = h + 1;
  if (x->height > EXPR_HEIGHT_LIMIT)
    return ev_error(ev, sp, "symbolic expression nested too deeply (limit %d)", EXPR_HEIGHT_LIMIT);
  memset(out, 0, sizeof *out);
  out->kind = V_EXPR;
  out->u.x = x;
  return true;
}

static const HlExpr *to_expr(Ev *ev, Value v, Span sp, const char *what) {
  if (v.kind == V_EXPR) return v.u.x;
  if (v.kind == V_NUM) {
    HlExpr *c = sym_const(ev, v.num, v.dim, sp);
    if (c && v.u.du) {
      c->unit = v.u.du->text;
      c->unit_factor = v.u.du->factor;
    }
    return c;
  }
  char x[96];
  ev_error(ev, sp, "%s needs numbers or symbolic expressions, found %s", what, v_describe(v, x, sizeof x));
  return NULL;
}

/* "a force (N)", or for a short symbolic operand "grf(1), a force (N)," */
static void describe_operand(const HlExpr *x, bool symbolic, char *buf, size_t n) {
  char d[96];
  dim_describe(x->dim, d, sizeof d);
  size_t len;
  char *t = symbolic ? plan_expr_text(x, &len) : NULL;
  size_t k = strlen(d) < n - 1 ? strlen(d) : n - 1;
  memcpy(buf, d, k);
  buf[k] = '\0';
  if (t && len <= 40 && k + len + 2 < n) {
    buf[k] = ' ';
    memcpy(buf + k + 1, t, len + 1);
  }
  hl_free(t);
}

bool ev_binary_sym(Ev *ev, int op, Value a, Value b, Span sp, Value *out) {
  const char *opname = lex_tok_name((TokType)op);
  char what[32];
  snprintf(what, sizeof what, "%s", opname);
  const HlExpr *x = to_expr(ev, a, sp, what), *y = x ? to_expr(ev, b, sp, what) : NULL;
  if (!x || !y) return false;
  HlExprOp eop;
  HlDim d = x->dim;
  bool of = false;
  char s1[160], s2[160];
  switch (op) {
  case TOK_PLUS:
  case TOK_MINUS:
  case TOK_LT:
  case TOK_LE:
  case TOK_GT:
  case TOK_GE:
  case TOK_EQ:
    if (!dim_eq(x->dim, y->dim)) {
      describe_operand(x, a.kind == V_EXPR, s1, sizeof s1);
      describe_operand(y, b.kind == V_EXPR, s2, sizeof s2);
      if (op == TOK_MINUS) return ev_error(ev, sp, "cannot subtract %s from %s", s2, s1);
      return ev_error(ev, sp, "cannot %s %s and %s", op == TOK_PLUS ? "add" : "compare", s1, s2);
    }
    eop = op == TOK_PLUS ? HL_EX_ADD : op == TOK_MINUS ? HL_EX_SUB : op == TOK_EQ ? HL_EX_EQ
          : (op == TOK_LT || op == TOK_LE) ? HL_EX_LE : HL_EX_GE;
    if (op >= TOK_EQ) d = (HlDim){{0}};
    if (op == TOK_MINUS && a.kind == V_NUM && a.num == 0 && dim_zero(a.dim) && !a.u.du) {
      HlExpr *neg = sym_node(ev, HL_EX_NEG, y->dim, sp, 1);
      if (!neg) return false;
      neg->args[0] = y;
      return sym_finish(ev, neg, sp, out);
    }
    break;
  case TOK_STAR: eop = HL_EX_MUL; d = dim_add(x->dim, y->dim, &of); break;
  case TOK_SLASH: eop = HL_EX_DIV; d = dim_sub(x->dim, y->dim, &of); break;
  case TOK_CARET:
    if (b.kind != V_NUM || !dim_zero(b.dim))
      return ev_error(ev, sp, "the exponent of a symbolic expression must be a plain number");
    eop = HL_EX_POW;
    if (!dim_zero(x->dim)) {
      if (b.num != floor(b.num) || fabs(b.num) > 100)
        return ev_error(ev, sp, "a quantity with a unit can only be raised to a whole power");
      d = dim_scale(x->dim, (int)b.num, &of);
    }
    break;
  case TOK_NE: return ev_error(ev, sp, "'!=' cannot be used on symbolic expressions");
  default: return ev_error(ev, sp, "cannot apply %s to symbolic expressions", opname);
  }
  if (of) return ev_error(ev, sp, "unit power too large");
  HlExpr *r = sym_node(ev, eop, d, sp, 2);
  if (!r) return false;
  r->args[0] = x;
  r->args[1] = y;
  return sym_finish(ev, r, sp, out);
}

static bool sym_unary(Ev *ev, HlExprOp op, const HlExpr *x, HlDim d, Span sp, Value *out) {
  HlExpr *r = sym_node(ev, op, d, sp, 1);
  if (!r) return false;
  r->args[0] = x;
  return sym_finish(ev, r, sp, out);
}

/* ---- installing ------------------------------------------------------------------------------ */
static const HlSetKind set_of[BI_COUNT] = {
    [BI_muscles] = HL_SET_MUSCLES, [BI_coordinates] = HL_SET_COORDINATES,
    [BI_rotations] = HL_SET_ROTATIONS, [BI_translations] = HL_SET_TRANSLATIONS,
    [BI_non_pelvis_coordinates] = HL_SET_NON_PELVIS, [BI_grf_components] = HL_SET_GRF_COMPONENTS,
    [BI_reserves] = HL_SET_RESERVES,
};

bool bi_install(Ev *ev, Scope *s) {
  Span none = {NULL, 0, 0};
  for (int i = 0; i < BI_COUNT; i++) {
    Name *n = intern(ev->in, bi_table[i].name, strlen(bi_table[i].name));
    if (!n) return ev_oom(ev);
    Value v;
    memset(&v, 0, sizeof v);
    if (set_of[i]) {
      v.kind = V_SET;
      v.u.set = set_of[i];
    } else {
      v.kind = V_BUILTIN;
      v.u.bi = i;
    }
    if (!scope_define(ev, s, n, v, none)) return false;
  }
  return true;
}

/* ---- argument binding -------------------------------------------------------------------------- */
typedef struct {
  Value v[8];
  Span sp[8];
  bool have[8];
} Args;

/* Bind positional and named arguments to params (at most 8); the first nreq are required. */
static bool bind(Ev *ev, const char *fname, Span csp, Value *args, Name **names, Span *spans, uint32_t n,
                 const char *const *params, int np, int nreq, Args *out) {
  memset(out, 0, sizeof *out);
  uint32_t pos = 0;
  for (uint32_t i = 0; i < n; i++) {
    int j = -1;
    if (names && names[i]) {
      for (int k = 0; k < np; k++)
        if (!strcmp(params[k], names[i]->s)) j = k;
      if (j < 0) {
        char list[160] = "";
        for (int k = 0; k < np; k++) {
          strncat(list, k ? ", " : "", sizeof list - strlen(list) - 1);
          strncat(list, params[k], sizeof list - strlen(list) - 1);
        }
        return ev_error(ev, spans[i], "%s has no parameter '%s' (parameters: %s)", fname, names[i]->s, list);
      }
    } else {
      if ((int)pos >= np)
        return ev_error(ev, spans[i], "%s takes at most %d argument%s", fname, np, np == 1 ? "" : "s");
      j = (int)pos++;
    }
    if (out->have[j]) return ev_error(ev, spans[i], "argument '%s' of %s is given twice", params[j], fname);
    out->have[j] = true;
    out->v[j] = args[i];
    out->sp[j] = spans[i];
  }
  for (int k = 0; k < nreq; k++)
    if (!out->have[k]) return ev_error(ev, csp, "%s needs the argument '%s'", fname, params[k]);
  return true;
}

static bool need_str(Ev *ev, const char *fname, const char *pname, Value v, Span sp) {
  if (v.kind == V_STR) return true;
  char x[96];
  return ev_error(ev, sp, "%s: '%s' must be a string, found %s", fname, pname, v_describe(v, x, sizeof x));
}

static bool need_dim(Ev *ev, const char *fname, const char *pname, Value v, Span sp, HlDim want) {
  char x[96], y[96];
  if (v.kind == V_NUM && dim_eq(v.dim, want)) return true;
  if (v.kind == V_NUM && dim_zero(v.dim))
    return ev_error(ev, sp, "%s: '%s' must be %s, found a plain number (write its unit, e.g. %s)", fname, pname,
                    dim_describe(want, x, sizeof x), dim_si_text(want, y, sizeof y));
  return ev_error(ev, sp, "%s: '%s' must be %s, found %s", fname, pname, dim_describe(want, x, sizeof x), v_describe(v, y, sizeof y));
}

static bool need_plain(Ev *ev, const char *fname, Value v, Span sp) {
  if (v.kind == V_NUM && dim_zero(v.dim)) return true;
  char x[96];
  return ev_error(ev, sp, "%s needs a plain number, found %s", fname, v_describe(v, x, sizeof x));
}

static bool need_list(Ev *ev, const char *fname, Value v, Span sp) {
  if (v.kind == V_LIST) return true;
  char x[96];
  return ev_error(ev, sp, "%s needs a list, found %s", fname, v_describe(v, x, sizeof x));
}

static Value rec_value(Rec *r) {
  Value v;
  memset(&v, 0, sizeof v);
  v.kind = V_REC;
  v.u.r = r;
  return v;
}

static bool put(Ev *ev, Rec *r, const char *key, Value v, Span sp) {
  Name *k = intern(ev->in, key, strlen(key));
  return (k && rec_put(ev, r, k, v, sp)) || ev_oom(ev);
}

static Value new_list(Ev *ev, uint32_t n, bool *ok) {
  Value v;
  memset(&v, 0, sizeof v);
  List *l = arena_alloc(ev->a, sizeof *l);
  Value *items = l ? arena_alloc(ev->a, (n ? n : 1) * sizeof *items) : NULL;
  if (!items) {
    *ok = ev_oom(ev);
    return v;
  }
  l->n = n;
  l->v = items;
  v.kind = V_LIST;
  v.u.l = l;
  *ok = true;
  return v;
}

static Value str_value(Ev *ev, const char *s, size_t n, bool *ok) {
  char *c = arena_strndup(ev->a, s, n);
  if (!c) {
    *ok = ev_oom(ev);
    return v_plain(0);
  }
  *ok = true;
  return v_str(c, (uint32_t)n);
}

/* ---- quantities ------------------------------------------------------------------------------- */
typedef enum { ARG_COORD, ARG_MUSCLE, ARG_GRF, ARG_RESERVE } ArgKind;

static bool is_translation_name(const char *s, size_t n) {
  return n > 3 && s[n - 3] == '_' && s[n - 2] == 't' && (s[n - 1] == 'x' || s[n - 1] == 'y' || s[n - 1] == 'z');
}

static bool quantity(Ev *ev, HlExprOp op, ArgKind ak, const char *fname, Value *args, uint32_t n, Span *spans,
                     Span csp, int dim_rot_m, int dim_rot_kg, int dim_rot_s, int trans_m, Value *out) {
  if (n != 1) return ev_error(ev, csp, "%s takes one argument", fname);
  Value a = args[0];
  HlExpr *x = sym_node(ev, op, (HlDim){{0}}, csp, 0);
  if (!x) return false;
  x->index = -1;
  bool translation = false;
  static const char *const kind_word[] = {"a coordinate", "a muscle", "a ground reaction component (0..5)", "a reserve actuator number (0, 1, ...)"};
  if (a.kind == V_STR && (ak == ARG_COORD || ak == ARG_MUSCLE)) {
    if (a.u.str.len == 0) return ev_error(ev, spans[0], "%s: the name is empty", fname);
    x->name = a.u.str.s;
    translation = ak == ARG_COORD && is_translation_name(a.u.str.s, a.u.str.len);
  } else if (a.kind == V_NUM && (ak == ARG_GRF || ak == ARG_RESERVE)) {
    if (!dim_zero(a.dim) || a.num != floor(a.num) || a.num < 0 || (ak == ARG_GRF && a.num > 5) || a.num > 1e6)
      return ev_error(ev, spans[0], "%s needs %s", fname, kind_word[ak]);
    x->index = (int)a.num;
  } else if (a.kind == V_EXPR && a.u.x->op == HL_EX_INDEX) {
    HlSetKind s = a.u.x->set;
    bool fits = (ak == ARG_COORD && (s == HL_SET_COORDINATES || s == HL_SET_ROTATIONS || s == HL_SET_TRANSLATIONS || s == HL_SET_NON_PELVIS)) ||
                (ak == ARG_MUSCLE && s == HL_SET_MUSCLES) || (ak == ARG_GRF && s == HL_SET_GRF_COMPONENTS) ||
                (ak == ARG_RESERVE && s == HL_SET_RESERVES);
    if (!fits)
      return ev_error(ev, spans[0], "%s needs %s, but '%s' runs over %s", fname, kind_word[ak], a.u.x->var_name, plan_set_name(s));
    x->var = a.u.x->var;
    x->var_name = a.u.x->var_name;
    translation = s == HL_SET_TRANSLATIONS;
  } else {
    char d[96];
    return ev_error(ev, spans[0], "%s needs %s%s, found %s", fname, kind_word[ak],
                    ak <= ARG_MUSCLE ? " name (a string)" : "", v_describe(a, d, sizeof d));
  }
  x->dim = dim_make(translation ? trans_m : dim_rot_m, dim_rot_kg, dim_rot_s);
  if (translation && op == HL_EX_MOMENT) x->dim = dim_make(1, 1, -2);
  if (translation && op == HL_EX_MOMENT_REF) x->dim = dim_make(1, 1, -2);
  memset(out, 0, sizeof *out);
  out->kind = V_EXPR;
  out->u.x = x;
  return true;
}

/* ---- file helpers ------------------------------------------------------------------------------ */
static const char *rel_path(Ev *ev, const char *p, char *buf, size_t n) {
  if (p[0] == '/' || !ev->main_dir || !ev->main_dir[0]) return p;
  snprintf(buf, n, "%s/%s", ev->main_dir, p);
  return buf;
}

/* ---- dispatch ---------------------------------------------------------------------------------- */
static bool minmax(Ev *ev, bool is_max, Value *args, uint32_t n, Span *spans, Span csp, Value *out) {
  const char *fname = is_max ? "max" : "min";
  Value *xs = args;
  Span *sp = spans;
  uint32_t k = n;
  if (n == 1 && args[0].kind == V_LIST) {
    xs = args[0].u.l->v;
    k = args[0].u.l->n;
    sp = NULL;
  }
  if (k == 0) return ev_error(ev, csp, "%s of an empty list", fname);
  Value best = xs[0];
  for (uint32_t i = 0; i < k; i++) {
    Span s = sp ? sp[i] : csp;
    if (xs[i].kind == V_EXPR || best.kind == V_EXPR) {
      if (i == 0) continue;
      const HlExpr *a = to_expr(ev, best, s, fname), *b = a ? to_expr(ev, xs[i], s, fname) : NULL;
      if (!b) return false;
      if (!dim_eq(a->dim, b->dim)) {
        char x[96], y[96];
        return ev_error(ev, s, "%s of %s and %s", fname, dim_describe(a->dim, x, sizeof x), dim_describe(b->dim, y, sizeof y));
      }
      HlExpr *r = sym_node(ev, is_max ? HL_EX_MAX : HL_EX_MIN, a->dim, s, 2);
      if (!r) return false;
      r->args[0] = a;
      r->args[1] = b;
      if (!sym_finish(ev, r, s, &best)) return false;
      continue;
    }
    if (xs[i].kind != V_NUM) {
      char x[96];
      return ev_error(ev, s, "%s needs numbers, found %s", fname, v_describe(xs[i], x, sizeof x));
    }
    if (!dim_eq(xs[i].dim, best.dim)) {
      char x[96], y[96];
      return ev_error(ev, s, "cannot compare %s and %s in %s", dim_describe(best.dim, x, sizeof x), dim_describe(xs[i].dim, y, sizeof y), fname);
    }
    if (is_max ? xs[i].num > best.num : xs[i].num < best.num) best = xs[i];
  }
  *out = best;
  return true;
}

static bool math1(Ev *ev, int id, Value a, Span sp, Value *out) {
  const char *fname = bi_table[id].name;
  HlDim z = {{0}};
  if (a.kind == V_EXPR) {
    HlExprOp op = id == BI_abs ? HL_EX_ABS : id == BI_sqrt ? HL_EX_SQRT : id == BI_exp ? HL_EX_EXP : id == BI_log ? HL_EX_LOG : id == BI_sin ? HL_EX_SIN : HL_EX_COS;
    HlDim d = a.u.x->dim;
    if (id == BI_sqrt) {
      for (int i = 0; i < HL_NDIM; i++)
        if (d.e[i] % 2) return ev_error(ev, sp, "sqrt of %s has no unit", dim_describe(d, (char[96]){0}, 96));
      for (int i = 0; i < HL_NDIM; i++) d.e[i] = (int8_t)(d.e[i] / 2);
    } else if (id != BI_abs) {
      if (!dim_zero(d)) return ev_error(ev, sp, "%s needs a plain number or an angle", fname);
      d = z;
    }
    if (id == BI_round || id == BI_floor) return ev_error(ev, sp, "%s cannot be applied to a symbolic expression", fname);
    return sym_unary(ev, op, a.u.x, d, sp, out);
  }
  if (a.kind != V_NUM) {
    char x[96];
    return ev_error(ev, sp, "%s needs a number, found %s", fname, v_describe(a, x, sizeof x));
  }
  switch (id) {
  case BI_abs: *out = a; out->num = fabs(a.num); return true;
  case BI_sqrt: {
    HlDim d;
    for (int i = 0; i < HL_NDIM; i++) {
      if (a.dim.e[i] % 2) {
        char x[96];
        return ev_error(ev, sp, "sqrt of %s has no unit", dim_describe(a.dim, x, sizeof x));
      }
      d.e[i] = (int8_t)(a.dim.e[i] / 2);
    }
    if (a.num < 0) return ev_error(ev, sp, "sqrt of a negative number");
    *out = v_num(sqrt(a.num), d, NULL);
    return true;
  }
  case BI_round:
  case BI_floor: {
    double f = a.u.du ? a.u.du->factor : 1;
    double x = a.num / f;
    x = id == BI_round ? round(x) : floor(x);
    *out = a;
    out->num = x * f;
    return true;
  }
  default:
    if (!dim_zero(a.dim)) {
      char x[96];
      return ev_error(ev, sp, "%s needs a plain number or an angle, found %s", fname, dim_describe(a.dim, x, sizeof x));
    }
    if (id == BI_log && a.num <= 0) return ev_error(ev, sp, "log of a number that is not positive");
    double r = id == BI_exp ? exp(a.num) : id == BI_log ? log(a.num) : id == BI_sin ? sin(a.num) : cos(a.num);
    if (isinf(r)) return ev_error(ev, sp, "number too large");
    *out = v_plain(r);
    return true;
  }
}

/* ---- scaled(...) and measure(...): a generic model fitted to the subject (docs/LANGUAGE.md) ---- */
static bool is_model_source(Value v) {
  return v.kind == V_REC && (v.u.r->kind == HL_BLOCK_MODEL ||
                             (v.u.r->tag && (!strcmp(v.u.r->tag, "osim") || !strcmp(v.u.r->tag, "bundled"))));
}

static bool is_str_list(Value v, uint32_t n) {
  if (v.kind != V_LIST || (n && v.u.l->n != n)) return false;
  for (uint32_t i = 0; i < v.u.l->n; i++)
    if (v.u.l->v[i].kind != V_STR || !v.u.l->v[i].u.str.len) return false;
  return true;
}

/* measure(pairs, bodies, axes = "XYZ"): pairs is ["A", "B"] or a list of such pairs (normalised
 * to the list); bodies a name or a list of names. */
static bool bi_measure(Ev *ev, Span csp, Value *args, Name **names, Span *spans, uint32_t n, Value *out) {
  static const char *const p[] = {"pairs", "bodies", "axes"};
  Args A;
  if (!bind(ev, "measure", csp, args, names, spans, n, p, 3, 2, &A)) return false;
  Value pairs = A.v[0];
  if (is_str_list(pairs, 2)) { /* one pair */
    bool ok = true;
    Value l = new_list(ev, 1, &ok);
    if (!ok) return false;
    l.u.l->v[0] = pairs;
    pairs = l;
  }
  bool good = pairs.kind == V_LIST && pairs.u.l->n > 0;
  for (uint32_t i = 0; good && i < pairs.u.l->n; i++) good = is_str_list(pairs.u.l->v[i], 2);
  if (!good) {
    char x[96];
    return ev_error(ev, A.sp[0], "measure: 'pairs' must be a pair of marker names [\"A\", \"B\"] or a list of pairs, found %s",
                    v_describe(A.v[0], x, sizeof x));
  }
  for (uint32_t i = 0; i < pairs.u.l->n; i++) {
    const List *pr = pairs.u.l->v[i].u.l;
    if (!strcmp(pr->v[0].u.str.s, pr->v[1].u.str.s))
      return ev_error(ev, A.sp[0], "measure: the markers of a pair coincide ('%s' twice): a distance needs two markers",
                      pr->v[0].u.str.s);
  }
  Value bodies = A.v[1];
  if (bodies.kind == V_STR) {
    bool ok = true;
    Value l = new_list(ev, 1, &ok);
    if (!ok) return false;
    l.u.l->v[0] = bodies;
    bodies = l;
  }
  if (!is_str_list(bodies, 0) || bodies.u.l->n == 0) {
    char x[96];
    return ev_error(ev, A.sp[1], "measure: 'bodies' must be a body name or a list of them, found %s", v_describe(A.v[1], x, sizeof x));
  }
  Value axes = A.have[2] ? A.v[2] : v_str("XYZ", 3);
  if (A.have[2]) {
    if (!need_str(ev, "measure", "axes", axes, A.sp[2])) return false;
    bool bad = axes.u.str.len == 0 || axes.u.str.len > 3;
    for (uint32_t i = 0; !bad && i < axes.u.str.len; i++) {
      char c = axes.u.str.s[i];
      bad = (c != 'X' && c != 'Y' && c != 'Z') || memchr(axes.u.str.s, c, i);
    }
    if (bad) return ev_error(ev, A.sp[2], "measure: 'axes' must name axes among X, Y and Z once each (\"XYZ\", \"Y\", \"XZ\"), found \"%s\"", axes.u.str.s);
  }
  Rec *r = rec_new(ev, 3);
  if (!r) return ev_oom(ev);
  r->tag = "measure";
  r->decl = csp;
  if (!put(ev, r, "pairs", pairs, A.sp[0]) || !put(ev, r, "bodies", bodies, A.sp[1]) ||
      !put(ev, r, "axes", axes, A.have[2] ? A.sp[2] : csp))
    return false;
  *out = rec_value(r);
  return true;
}

/* A factor of scaled(factors = ...): a plain number > 0 or a list of three. */
static bool good_factor(Value v) {
  if (v.kind == V_NUM) return dim_zero(v.dim) && v.num > 0 && isfinite(v.num);
  if (v.kind != V_LIST || v.u.l->n != 3) return false;
  for (int k = 0; k < 3; k++)
    if (!good_factor(v.u.l->v[k]) || v.u.l->v[k].kind != V_NUM) return false;
  return true;
}

/* scaled(model, static, setup, markers, measurements, factors, time, place_markers) */
static bool bi_scaled(Ev *ev, Span csp, Value *args, Name **names, Span *spans, uint32_t n, Value *out) {
  static const char *const p[] = {"model", "static", "setup", "markers", "measurements", "factors", "time", "place_markers"};
  Args A;
  char x[96];
  if (!bind(ev, "scaled", csp, args, names, spans, n, p, 8, 1, &A)) return false;
  if (!is_model_source(A.v[0]))
    return ev_error(ev, A.sp[0], "scaled: 'model' must be the generic model: a model block, osim(\"file.osim\") or bundled(\"name\"), found %s",
                    v_describe(A.v[0], x, sizeof x));
  for (int k = 1; k <= 3; k++)
    if (A.have[k] && (!need_str(ev, "scaled", p[k], A.v[k], A.sp[k]))) return false;
  if (A.have[4]) {
    Value m = A.v[4];
    if (m.kind != V_REC || m.u.r->tag || m.u.r->kind || m.u.r->n == 0)
      return ev_error(ev, A.sp[4], "scaled: 'measurements' must be a record of measure(...) by name, e.g. {thigh = measure([\"hip\", \"knee\"], bodies = \"femur_r\")}, found %s",
                      v_describe(m, x, sizeof x));
    for (uint32_t i = 0; i < m.u.r->n; i++) {
      Value e = m.u.r->vals[i];
      if (!(e.kind == V_REC && e.u.r->tag && !strcmp(e.u.r->tag, "measure")))
        return ev_error(ev, m.u.r->spans[i], "scaled: measurement '%s' must be measure(pairs, bodies = ...), found %s",
                        m.u.r->keys[i]->s, v_describe(e, x, sizeof x));
    }
  }
  if (A.have[5]) {
    Value f = A.v[5];
    if (f.kind != V_REC || f.u.r->tag || f.u.r->kind || f.u.r->n == 0)
      return ev_error(ev, A.sp[5], "scaled: 'factors' must be a record of factors by body, e.g. {torso = 1.05, tibia_r = [1, 1.1, 1]}, found %s",
                      v_describe(f, x, sizeof x));
    for (uint32_t i = 0; i < f.u.r->n; i++)
      if (!good_factor(f.u.r->vals[i]))
        return ev_error(ev, f.u.r->spans[i], "scaled: the factor of '%s' must be a plain number > 0 or a list of three (X, Y, Z), found %s",
                        f.u.r->keys[i]->s, v_describe(f.u.r->vals[i], x, sizeof x));
  }
  if (A.have[6]) {
    Value t = A.v[6];
    HlDim time = dim_make(0, 0, 1);
    bool ok = t.kind == V_LIST && t.u.l->n == 2;
    for (uint32_t k = 0; ok && k < 2; k++) ok = t.u.l->v[k].kind == V_NUM && dim_eq(t.u.l->v[k].dim, time) && isfinite(t.u.l->v[k].num);
    if (!ok) return ev_error(ev, A.sp[6], "scaled: 'time' must be [start, end] in s (e.g. [0.5 s, 1.5 s]), found %s", v_describe(t, x, sizeof x));
    if (!(t.u.l->v[0].num <= t.u.l->v[1].num)) return ev_error(ev, A.sp[6], "scaled: 'time' must have start <= end");
  }
  if (A.have[7] && A.v[7].kind != V_BOOL)
    return ev_error(ev, A.sp[7], "scaled: 'place_markers' must be true or false, found %s", v_describe(A.v[7], x, sizeof x));
  if (!A.have[2] && !A.have[4] && !A.have[5])
    return ev_error(ev, csp, "scaled: give the ScaleTool 'setup', 'measurements' or 'factors' (nothing says how to scale)");
  if (!A.have[2] && !A.have[1] && (A.have[4] || (A.have[7] && A.v[7].num)))
    return ev_error(ev, csp, "scaled: %s the static trial: give 'static' (a .trc file)", A.have[4] ? "measurements need" : "placing markers needs");
  Rec *r = rec_new(ev, 8);
  if (!r) return ev_oom(ev);
  r->tag = "scaled";
  r->decl = csp;
  for (int k = 0; k < 8; k++)
    if (A.have[k] && !put(ev, r, p[k], A.v[k], A.sp[k])) return false;
  *out = rec_value(r);
  return true;
}

bool bi_call(Ev *ev, int id, const Node *call, Value *args, Name **names, Span *spans, uint32_t n, Value *out) {
  Span csp = call ? call->span : (n ? spans[0] : (Span){NULL, 0, 0});
  const char *fname = bi_name(id);
  Args A;
  bool ok = true;
  HlDim force = dim_make(1, 1, -2), time = dim_make(0, 0, 1), pressure = dim_make(-1, 1, -2);
  bool named = false;
  for (uint32_t i = 0; i < n; i++)
    if (names && names[i]) named = true;
  switch (id) {
  case BI_osim:
  case BI_bundled: {
    static const char *const p_osim[] = {"path"}, *const p_b[] = {"name"};
    if (!bind(ev, fname, csp, args, names, spans, n, id == BI_osim ? p_osim : p_b, 1, 1, &A)) return false;
    if (!need_str(ev, fname, id == BI_osim ? "path" : "name", A.v[0], A.sp[0])) return false;
    Rec *r = rec_new(ev, 2);
    if (!r) return ev_oom(ev);
    r->tag = fname;
    r->decl = csp;
    if (!put(ev, r, id == BI_osim ? "path" : "name", A.v[0], A.sp[0])) return false;
    *out = rec_value(r);
    return true;
  }
  case BI_vertical_force: {
    static const char *const p[] = {"on", "size"};
    if (!bind(ev, fname, csp, args, names, spans, n, p, 2, 2, &A)) return false;
    if (!need_str(ev, fname, "on", A.v[0], A.sp[0]) || !need_dim(ev, fname, "size", A.v[1], A.sp[1], force)) return false;
    Rec *r = rec_new(ev, 2);
    if (!r) return ev_oom(ev);
    r->tag = fname;
    r->decl = csp;
    if (!put(ev, r, "on", A.v[0], A.sp[0]) || !put(ev, r, "size", A.v[1], A.sp[1])) return false;
    *out = rec_value(r);
    return true;
  }
  case BI_touchdown_to_touchdown: {
    static const char *const p[] = {"before", "after", "foot"};
    if (!bind(ev, fname, csp, args, names, spans, n, p, 3, 0, &A)) return false;
    Rec *r = rec_new(ev, 3);
    if (!r) return ev_oom(ev);
    r->tag = fname;
    r->decl = csp;
    Value zero = v_num(0, time, NULL);
    for (int k = 0; k < 2; k++) {
      Value v = A.have[k] ? A.v[k] : zero;
      if (A.have[k] && !need_dim(ev, fname, p[k], v, A.sp[k], time)) return false;
      if (v.num < 0) return ev_error(ev, A.sp[k], "%s: '%s' cannot be negative", fname, p[k]);
      if (!put(ev, r, p[k], v, A.have[k] ? A.sp[k] : csp)) return false;
    }
    Value foot = A.have[2] ? A.v[2] : v_str("right", 5);
    if (A.have[2]) {
      if (!need_str(ev, fname, "foot", foot, A.sp[2])) return false;
      if (strcmp(foot.u.str.s, "right") && strcmp(foot.u.str.s, "left"))
        return ev_error(ev, A.sp[2], "%s: 'foot' must be \"right\" or \"left\"", fname);
    }
    if (!put(ev, r, "foot", foot, A.have[2] ? A.sp[2] : csp)) return false;
    *out = rec_value(r);
    return true;
  }
  case BI_motion_files:
  case BI_motion_capture: {
    /* motion_capture: the same trials, the pattern naming marker files (.trc) solved by IK;
     * `ik` optionally names an OpenSim IK setup (its IKTaskSet and time range) */
    static const char *const p[] = {"pattern", "grf", "crop", "ik"};
    int np = id == BI_motion_capture ? 4 : 3;
    if (!bind(ev, fname, csp, args, names, spans, n, p, np, 1, &A)) return false;
    if (!need_str(ev, fname, "pattern", A.v[0], A.sp[0])) return false;
    if (A.have[1] && !need_str(ev, fname, "grf", A.v[1], A.sp[1])) return false;
    if (np == 4 && A.have[3] && !need_str(ev, fname, "ik", A.v[3], A.sp[3])) return false;
    if (A.have[2] && !(A.v[2].kind == V_REC && A.v[2].u.r->tag && !strcmp(A.v[2].u.r->tag, "touchdown_to_touchdown"))) {
      char x[96];
      return ev_error(ev, A.sp[2], "%s: 'crop' must be touchdown_to_touchdown(...), found %s", fname, v_describe(A.v[2], x, sizeof x));
    }
    Rec *r = rec_new(ev, (uint32_t)np);
    if (!r) return ev_oom(ev);
    r->tag = fname;
    r->decl = csp;
    for (int k = 0; k < np; k++)
      if (A.have[k] && !put(ev, r, p[k], A.v[k], A.sp[k])) return false;
    *out = rec_value(r);
    return true;
  }
  case BI_scaled: return bi_scaled(ev, csp, args, names, spans, n, out);
  case BI_measure: return bi_measure(ev, csp, args, names, spans, n, out);
  case BI_by_volume: {
    static const char *const p[] = {"specific_tension"};
    if (!bind(ev, fname, csp, args, names, spans, n, p, 1, 1, &A)) return false;
    if (!need_dim(ev, fname, "specific_tension", A.v[0], A.sp[0], pressure)) return false;
    if (A.v[0].num <= 0) return ev_error(ev, A.sp[0], "%s: 'specific_tension' must be positive", fname);
    Rec *r = rec_new(ev, 1);
    if (!r) return ev_oom(ev);
    r->tag = fname;
    r->decl = csp;
    if (!put(ev, r, "specific_tension", A.v[0], A.sp[0])) return false;
    *out = rec_value(r);
    return true;
  }
  default: break;
  }
  if (bi_table[id].where == BI_PROBLEM && !ev->in_problem)
    return ev_error(ev, csp, "%s is a model quantity: use it inside a problem block", fname);
  if (named) {
    for (uint32_t i = 0; i < n; i++)
      if (names[i]) return ev_error(ev, spans[i], "%s takes no named arguments", fname);
  }
  switch (id) {
  case BI_len:
    if (n != 1) return ev_error(ev, csp, "len takes one argument");
    if (args[0].kind == V_LIST) *out = v_plain(args[0].u.l->n);
    else if (args[0].kind == V_REC) *out = v_plain(args[0].u.r->n);
    else if (args[0].kind == V_STR) {
      uint32_t c = 0;
      for (uint32_t i = 0; i < args[0].u.str.len; i++)
        if (((unsigned char)args[0].u.str.s[i] & 0xC0) != 0x80) c++;
      *out = v_plain(c);
    } else {
      char x[96];
      if (args[0].kind == V_SET) return ev_error(ev, spans[0], "the size of the model set '%s' is known only when the model is loaded", plan_set_name((HlSetKind)args[0].u.set));
      return ev_error(ev, spans[0], "len needs a list, a string or a record, found %s", v_describe(args[0], x, sizeof x));
    }
    return true;
  case BI_map:
  case BI_filter: {
    if (n != 2) return ev_error(ev, csp, "%s takes two arguments: a function and a list", fname);
    if (!need_list(ev, fname, args[1], spans[1])) return false;
    List *in = args[1].u.l;
    Value res = new_list(ev, in->n, &ok);
    if (!ok) return false;
    uint32_t k = 0;
    for (uint32_t i = 0; i < in->n; i++) {
      Value r;
      if (!ev_call(ev, args[0], &in->v[i], 1, spans[0], &r)) return false;
      if (id == BI_map) res.u.l->v[k++] = r;
      else {
        if (r.kind != V_BOOL) return ev_error(ev, spans[0], "the function given to filter must return true or false");
        if (r.num) res.u.l->v[k++] = in->v[i];
      }
    }
    res.u.l->n = k;
    *out = res;
    return true;
  }
  case BI_range: {
    if (n < 1 || n > 3) return ev_error(ev, csp, "range takes 1 to 3 arguments: range(n), range(a, b), range(a, b, step)");
    double a = 0, b, st = 1;
    for (uint32_t i = 0; i < n; i++)
      if (!need_plain(ev, fname, args[i], spans[i])) return false;
    if (n == 1) b = args[0].num;
    else {
      a = args[0].num;
      b = args[1].num;
      if (n == 3) st = args[2].num;
    }
    if (st == 0) return ev_error(ev, spans[2], "range step cannot be 0");
    double cnt = ceil((b - a) / st);
    if (cnt < 0 || isnan(cnt)) cnt = 0;
    if (cnt > 1e6) return ev_error(ev, csp, "range too large (%.0f items; limit 1000000)", cnt);
    ev->steps += (long)cnt;
    Value res = new_list(ev, (uint32_t)cnt, &ok);
    if (!ok) return false;
    for (uint32_t i = 0; i < (uint32_t)cnt; i++) res.u.l->v[i] = v_plain(a + st * i);
    *out = res;
    return true;
  }
  case BI_str: {
    if (n != 1) return ev_error(ev, csp, "str takes one argument");
    size_t len;
    char *s = v_to_text(ev, args[0], &len);
    if (!s) return ev_oom(ev);
    *out = v_str(s, (uint32_t)len);
    return true;
  }
  case BI_min:
  case BI_max:
    if (n == 0) return ev_error(ev, csp, "%s needs at least one argument", fname);
    return minmax(ev, id == BI_max, args, n, spans, csp, out);
  case BI_abs:
  case BI_sqrt:
  case BI_exp:
  case BI_log:
  case BI_sin:
  case BI_cos:
  case BI_round:
  case BI_floor:
    if (n != 1) return ev_error(ev, csp, "%s takes one argument", fname);
    return math1(ev, id, args[0], spans[0], out);
  case BI_sum: {
    if (n != 1 || args[0].kind != V_LIST) return ev_error(ev, csp, "sum takes a list, or is written sum(x in set: expression)");
    List *l = args[0].u.l;
    Value acc = v_plain(0);
    for (uint32_t i = 0; i < l->n; i++) {
      if (i == 0) acc = l->v[0];
      else {
        Value a = acc, b = l->v[i];
        if (a.kind == V_EXPR || b.kind == V_EXPR) {
          if (!ev_binary_sym(ev, TOK_PLUS, a, b, spans[0], &acc)) return false;
        } else if (a.kind != V_NUM || b.kind != V_NUM) {
          return ev_error(ev, spans[0], "sum needs a list of numbers");
        } else if (!dim_eq(a.dim, b.dim)) {
          char x[96], y[96];
          return ev_error(ev, spans[0], "cannot add %s and %s in sum", dim_describe(a.dim, x, sizeof x), dim_describe(b.dim, y, sizeof y));
        } else {
          acc = v_num(a.num + b.num, a.dim, a.u.du);
        }
      }
    }
    if (l->n == 1 && acc.kind != V_NUM && acc.kind != V_EXPR) return ev_error(ev, spans[0], "sum needs a list of numbers");
    *out = acc;
    return true;
  }
  case BI_join: {
    if (n < 1 || n > 2 || !need_list(ev, fname, args[0], spans[0])) return n < 1 || n > 2 ? ev_error(ev, csp, "join takes a list and an optional separator") : false;
    if (n == 2 && !need_str(ev, fname, "separator", args[1], spans[1])) return false;
    const char *sep = n == 2 ? args[1].u.str.s : "";
    size_t seplen = n == 2 ? args[1].u.str.len : 0;
    size_t total = 0;
    List *l = args[0].u.l;
    char **parts = arena_alloc(ev->a, (l->n ? l->n : 1) * sizeof *parts);
    size_t *lens = arena_alloc(ev->a, (l->n ? l->n : 1) * sizeof *lens);
    if (!parts || !lens) return ev_oom(ev);
    for (uint32_t i = 0; i < l->n; i++) {
      parts[i] = v_to_text(ev, l->v[i], &lens[i]);
      if (!parts[i]) return ev_oom(ev);
      total += lens[i] + seplen;
      if (total > (1u << 24)) return ev_error(ev, csp, "string too long (limit %d bytes)", 1 << 24);
    }
    char *s = arena_alloc(ev->a, total + 1);
    if (!s) return ev_oom(ev);
    size_t k = 0;
    for (uint32_t i = 0; i < l->n; i++) {
      if (i) {
        memcpy(s + k, sep, seplen);
        k += seplen;
      }
      memcpy(s + k, parts[i], lens[i]);
      k += lens[i];
    }
    s[k] = '\0';
    *out = v_str(s, (uint32_t)k);
    return true;
  }
  case BI_keys: {
    if (n != 1 || args[0].kind != V_REC) return ev_error(ev, csp, "keys takes a record");
    Rec *r = args[0].u.r;
    Value res = new_list(ev, r->n, &ok);
    if (!ok) return false;
    for (uint32_t i = 0; i < r->n; i++) res.u.l->v[i] = v_str(r->keys[i]->s, r->keys[i]->len);
    *out = res;
    return true;
  }
  case BI_has: {
    if (n != 2 || args[0].kind != V_REC || args[1].kind != V_STR) return ev_error(ev, csp, "has takes a record and a field name (a string)");
    Name *k = intern(ev->in, args[1].u.str.s, args[1].u.str.len);
    if (!k) return ev_oom(ev);
    *out = v_bool(rec_get(args[0].u.r, k) != NULL);
    return true;
  }
  case BI_concat: {
    List one = {n, args};
    if (n == 0) return ev_error(ev, csp, "concat takes lists: concat(a, b, ...) or concat([a, b, ...])");
    List *l = n == 1 && args[0].kind == V_LIST && (args[0].u.l->n == 0 || args[0].u.l->v[0].kind == V_LIST) ? args[0].u.l : &one;
    uint64_t total = 0;
    for (uint32_t i = 0; i < l->n; i++) {
      if (l->v[i].kind != V_LIST) return ev_error(ev, l == &one ? spans[i] : spans[0], "concat takes lists: concat(a, b, ...) or concat([a, b, ...])");
      total += l->v[i].u.l->n;
    }
    if (total > 10000000) return ev_error(ev, csp, "list too long (limit 10000000 items)");
    if (ev->a->total + total * sizeof(Value) > (256u << 20)) return ev_error(ev, csp, "the study uses too much memory (limit 256 MB)");
    ev->steps += (long)total;
    Value res = new_list(ev, (uint32_t)total, &ok);
    if (!ok) return false;
    uint32_t k = 0;
    for (uint32_t i = 0; i < l->n; i++) {
      memcpy(res.u.l->v + k, l->v[i].u.l->v, l->v[i].u.l->n * sizeof(Value));
      k += l->v[i].u.l->n;
    }
    *out = res;
    return true;
  }
  case BI_file_exists: {
    if (n != 1 || !need_str(ev, fname, "path", args[0], n ? spans[0] : csp)) return n != 1 ? ev_error(ev, csp, "file_exists takes a path") : false;
    char buf[4096];
    struct stat st;
    *out = v_bool(stat(rel_path(ev, args[0].u.str.s, buf, sizeof buf), &st) == 0);
    return true;
  }
  case BI_basename:
  case BI_dirname: {
    if (n != 1 || !need_str(ev, fname, "path", args[0], n ? spans[0] : csp)) return n != 1 ? ev_error(ev, csp, "%s takes a path", fname) : false;
    const char *s = args[0].u.str.s;
    size_t len = args[0].u.str.len;
    while (len > 1 && s[len - 1] == '/') len--;
    size_t slash = len;
    while (slash > 0 && s[slash - 1] != '/') slash--;
    if (id == BI_basename) *out = str_value(ev, s + slash, len - slash, &ok);
    else if (slash == 0) *out = v_str(".", 1);
    else *out = str_value(ev, s, slash > 1 ? slash - 1 : 1, &ok);
    return ok;
  }
  case BI_path_join: {
    if (n == 0) return ev_error(ev, csp, "path_join takes one or more strings");
    size_t total = 0;
    for (uint32_t i = 0; i < n; i++) {
      if (!need_str(ev, fname, "part", args[i], spans[i])) return false;
      total += args[i].u.str.len + 1;
    }
    char *s = arena_alloc(ev->a, total + 1);
    if (!s) return ev_oom(ev);
    size_t k = 0;
    for (uint32_t i = 0; i < n; i++) {
      const char *p = args[i].u.str.s;
      size_t len = args[i].u.str.len;
      if (p[0] == '/') k = 0;
      else if (k && s[k - 1] != '/') s[k++] = '/';
      memcpy(s + k, p, len);
      k += len;
    }
    s[k] = '\0';
    *out = v_str(s, (uint32_t)k);
    return true;
  }
  /* model quantities: units per docs/FORMULATION.md 6.2 (rotations in rad, translations in m) */
  case BI_q: return quantity(ev, HL_EX_Q, ARG_COORD, fname, args, n, spans, csp, 0, 0, 0, 1, out);
  case BI_q_ref: return quantity(ev, HL_EX_Q_REF, ARG_COORD, fname, args, n, spans, csp, 0, 0, 0, 1, out);
  case BI_qdot: return quantity(ev, HL_EX_QDOT, ARG_COORD, fname, args, n, spans, csp, 0, 0, -1, 1, out);
  case BI_qdot_ref: return quantity(ev, HL_EX_QDOT_REF, ARG_COORD, fname, args, n, spans, csp, 0, 0, -1, 1, out);
  case BI_qddot: return quantity(ev, HL_EX_QDDOT, ARG_COORD, fname, args, n, spans, csp, 0, 0, -2, 1, out);
  case BI_moment: return quantity(ev, HL_EX_MOMENT, ARG_COORD, fname, args, n, spans, csp, 2, 1, -2, 2, out);
  case BI_moment_ref: return quantity(ev, HL_EX_MOMENT_REF, ARG_COORD, fname, args, n, spans, csp, 2, 1, -2, 2, out);
  case BI_activation: return quantity(ev, HL_EX_ACTIVATION, ARG_MUSCLE, fname, args, n, spans, csp, 0, 0, 0, 0, out);
  case BI_activation_dot: return quantity(ev, HL_EX_ACTIVATION_DOT, ARG_MUSCLE, fname, args, n, spans, csp, 0, 0, -1, 0, out);
  case BI_tendon_force: return quantity(ev, HL_EX_TENDON_FORCE, ARG_MUSCLE, fname, args, n, spans, csp, 1, 1, -2, 0, out);
  case BI_tendon_force_norm: return quantity(ev, HL_EX_TENDON_FORCE_NORM, ARG_MUSCLE, fname, args, n, spans, csp, 0, 0, 0, 0, out);
  case BI_tendon_force_norm_dot: return quantity(ev, HL_EX_TENDON_FORCE_NORM_DOT, ARG_MUSCLE, fname, args, n, spans, csp, 0, 0, -1, 0, out);
  case BI_volume_fraction: return quantity(ev, HL_EX_VOLUME_FRACTION, ARG_MUSCLE, fname, args, n, spans, csp, 0, 0, 0, 0, out);
  case BI_grf: return quantity(ev, HL_EX_GRF, ARG_GRF, fname, args, n, spans, csp, 1, 1, -2, 1, out);
  case BI_grf_ref: return quantity(ev, HL_EX_GRF_REF, ARG_GRF, fname, args, n, spans, csp, 1, 1, -2, 1, out);
  case BI_reserve: return quantity(ev, HL_EX_RESERVE, ARG_RESERVE, fname, args, n, spans, csp, 2, 1, -2, 2, out);
  case BI_integral: {
    if (n != 1) return ev_error(ev, csp, "integral takes one argument");
    const HlExpr *x = to_expr(ev, args[0], spans[0], "integral");
    if (!x) return false;
    bool of = false;
    HlDim d = dim_add(x->dim, time, &of);
    if (of) return ev_error(ev, csp, "unit power too large");
    return sym_unary(ev, HL_EX_INTEGRAL, x, d, csp, out);
  }
  case BI_bound_scale: {
    if (n != 1 || args[0].kind != V_EXPR || args[0].u.x->op < HL_EX_Q || args[0].u.x->op > HL_EX_VOLUME_FRACTION)
      return ev_error(ev, csp, "bound_scale takes one model quantity, as in bound_scale(qddot(c))");
    return sym_unary(ev, HL_EX_BOUND_SCALE, args[0].u.x, args[0].u.x->dim, csp, out);
  }
  case BI_assert: {
    if (n < 1 || n > 2 || args[0].kind != V_BOOL) return ev_error(ev, csp, "assert takes a condition (true or false) and an optional message");
    if (n == 2 && !need_str(ev, fname, "message", args[1], spans[1])) return false;
    if (!args[0].num) {
      if (n == 2) return ev_error(ev, csp, "assertion failed: %.300s", args[1].u.str.s);
      return ev_error(ev, csp, "assertion failed");
    }
    *out = v_bool(true);
    return true;
  }
  default: return ev_error(ev, csp, "%s cannot be called", fname);
  }
}
