/* parse.c: the study-language parser — recursive descent with panic-mode error recovery.
 *
 * Errors are recorded and parsing resumes at the next line of the current block (or at the
 * '}' that closes it), so one run reports several errors. Unclosed brackets name their
 * opener: "expected '}' (to close 'problem' at line 3)". Nesting is limited (max_depth) so
 * deeply nested input is an error, not a stack overflow. */
#include <stdio.h>
#include <string.h>

#include "lang_impl.h"

typedef struct {
  Lexer lx;
  Token cur, nxt;
  Diag *d;
  Arena *a;
  Interner *in;
  const SrcFile *f;
  int depth, max_depth;
  bool oom;
  Name *n_sum, *n_by;
  uint32_t prev_end; /* end of the last consumed token */
  bool quiet;        /* a lexer error was reported in this statement: no follow-on errors */
  bool report;       /* parsing the items of a report block */
} Parser;

static void fetch(Parser *p) {
  for (;;) {
    p->nxt = lex_next(&p->lx);
    if (p->nxt.type != TOK_ERROR) return;
    Span sp = {p->f, p->nxt.start, p->nxt.end};
    if (!strcmp(p->nxt.msg, "out of memory")) p->oom = true;
    diag_error(p->d, sp, "%s", p->nxt.msg);
    p->quiet = true;
  }
}

static void advance(Parser *p) {
  p->prev_end = p->cur.end;
  p->cur = p->nxt;
  fetch(p);
}

static Span tok_span(Parser *p, Token t) {
  Span s = {p->f, t.start, t.end};
  return s;
}

static Span join(Span a, Span b) {
  Span s = {a.file, a.start, b.end > a.end ? b.end : a.end};
  return s;
}

static const char *describe(Parser *p, Token t, char *buf, size_t n) {
  switch (t.type) {
  case TOK_NAME: snprintf(buf, n, "name '%.40s'", t.name->s); break;
  case TOK_NUMBER: snprintf(buf, n, "number '%.*s'", (int)(t.end - t.start > 40 ? 40 : t.end - t.start), p->f->text + t.start); break;
  case TOK_STRING: snprintf(buf, n, "string"); break;
  default: snprintf(buf, n, "%s", lex_tok_name(t.type));
  }
  return buf;
}

static void *node(Parser *p, NodeKind k, Span sp) {
  bool leaf = k == N_NUM || k == N_BOOL || k == N_NAME || k == N_STRPART;
  Node *n = arena_calloc(p->a, 1, leaf ? NODE_LEAF_SIZE : sizeof *n);
  if (!n) {
    p->oom = true;
    diag_oom(p->d);
    return NULL;
  }
  n->kind = k;
  n->span = sp;
  n->opspan = sp;
  return n;
}

static bool err_expected(Parser *p, const char *what) {
  char b[96];
  if (p->quiet) return false;
  return diag_error(p->d, tok_span(p, p->cur), "expected %s, found %s", what, describe(p, p->cur, b, sizeof b));
}

static bool check(Parser *p, TokType t) { return p->cur.type == t; }

/* Names, and declaration keywords where only a field name can stand (model = ..., .trials) */
static bool is_decl_kw(TokType t) { return t >= TOK_SUBJECT && t <= TOK_REPORT; }
static bool namelike(Token t) { return t.type == TOK_NAME || is_decl_kw(t.type); }

static bool accept(Parser *p, TokType t) {
  if (!check(p, t)) return false;
  advance(p);
  return true;
}

static bool expect(Parser *p, TokType t, const char *ctx) {
  if (accept(p, t)) return true;
  char w[128];
  snprintf(w, sizeof w, "%s%s%s", lex_tok_name(t), ctx ? " " : "", ctx ? ctx : "");
  return err_expected(p, w);
}

static void skip_newlines(Parser *p) {
  while (check(p, TOK_NEWLINE)) advance(p);
}

/* Growable node list in the arena (doubling; old copies stay in the arena until it is freed). */
typedef struct {
  Node **v;
  Name **names;
  uint32_t n, cap;
  bool with_names;
} NodeList;

static bool list_push(Parser *p, NodeList *l, Node *x, Name *nm) {
  if (l->n == l->cap) {
    uint32_t cap = l->cap ? l->cap * 2 : 4;
    Node **v = arena_alloc(p->a, cap * sizeof *v);
    Name **nv = l->with_names ? arena_alloc(p->a, cap * sizeof *nv) : NULL;
    if (!v || (l->with_names && !nv)) {
      p->oom = true;
      return diag_oom(p->d);
    }
    if (l->n) memcpy(v, l->v, l->n * sizeof *v);
    if (l->with_names && l->n) memcpy(nv, l->names, l->n * sizeof *nv);
    l->v = v;
    l->names = nv;
    l->cap = cap;
  }
  l->v[l->n] = x;
  if (l->with_names) l->names[l->n] = nm;
  l->n++;
  return true;
}

static Node *parse_expr(Parser *p);

static bool enter(Parser *p) {
  if (++p->depth > p->max_depth) {
    diag_error(p->d, tok_span(p, p->cur), "expression nested too deeply (limit %d)", p->max_depth);
    return false;
  }
  return true;
}

/* ---- units: NAME|% [^ [-]INT] { (*|/) NAME [^ [-]INT] } ---------------------------------- */
static bool is_unit_tok(Token t) { return (t.type == TOK_NAME && t.name->unit) || t.type == TOK_PERCENT; }

static bool unit_atom(Parser *p, UnitSpec *u, int sign, char *text, size_t *tn, size_t cap) {
  const UnitDef *ud;
  Token t = p->cur;
  if (t.type == TOK_PERCENT) ud = &lang_units[unit_lookup("%", 1)];
  else ud = &lang_units[t.name->unit - 1];
  advance(p);
  int power = 1;
  char pw[16] = "";
  if (check(p, TOK_CARET)) {
    advance(p);
    int neg = accept(p, TOK_MINUS) ? -1 : 1;
    if (!check(p, TOK_NUMBER) || p->cur.num > 12 || p->cur.num != (double)(int)p->cur.num) {
      err_expected(p, "a small whole number as the power of a unit");
      p->quiet = true;
      return false;
    }
    power = neg * (int)p->cur.num;
    snprintf(pw, sizeof pw, "^%d", power);
    advance(p);
  }
  bool of = false;
  u->dim = dim_add(u->dim, dim_scale(ud->dim, sign * power, &of), &of);
  double f = 1;
  for (int i = 0; i < (power < 0 ? -power : power); i++) f *= ud->factor;
  u->factor = (sign * power > 0) ? u->factor * f : u->factor / f;
  if (ud->flags & UNIT_ANGLE) u->angle = true;
  int w = snprintf(text + *tn, cap - *tn, "%s%s", ud->name, pw);
  if (w > 0) *tn = *tn + (size_t)w < cap ? *tn + (size_t)w : cap - 1;
  return !of;
}

/* after a number (juxtaposed) or after `in` */
static UnitSpec *parse_unit(Parser *p, bool after_in) {
  UnitSpec *u = arena_calloc(p->a, 1, sizeof *u);
  if (!u) {
    p->oom = true;
    diag_oom(p->d);
    return NULL;
  }
  u->factor = 1;
  char text[128];
  size_t tn = 0;
  text[0] = '\0';
  if (after_in && check(p, TOK_NUMBER) && p->cur.num == 1 && p->nxt.type == TOK_SLASH) {
    advance(p);
    tn = (size_t)snprintf(text, sizeof text, "1");
  } else {
    if (!is_unit_tok(p->cur)) {
      err_expected(p, "a unit (such as m, kg, s, N, deg, %)");
      return NULL;
    }
    if (!unit_atom(p, u, 1, text, &tn, sizeof text)) goto too_big;
  }
  while ((check(p, TOK_STAR) || check(p, TOK_SLASH)) && is_unit_tok(p->nxt)) {
    int sign = check(p, TOK_STAR) ? 1 : -1;
    if (tn + 2 < sizeof text) {
      text[tn++] = sign > 0 ? '*' : '/';
      text[tn] = '\0';
    }
    advance(p);
    if (!unit_atom(p, u, sign, text, &tn, sizeof text)) goto too_big;
  }
  u->text = arena_strdup(p->a, text);
  if (!u->text) {
    p->oom = true;
    diag_oom(p->d);
    return NULL;
  }
  return u;
too_big:
  if (!p->quiet) diag_error(p->d, tok_span(p, p->cur), "unit power too large");
  return NULL;
}

/* ---- strings with interpolation ----------------------------------------------------------- */
static Node *parse_sub_expr(Parser *p, uint32_t start, uint32_t end);

static Node *parse_string(Parser *p) {
  Token t = p->cur;
  advance(p);
  Node *s = node(p, N_STR, tok_span(p, t));
  if (!s) return NULL;
  NodeList parts = {0};
  const char *src = p->f->text;
  uint32_t i = t.start + 1, e = t.end - 1;
  char *buf = arena_alloc(p->a, e - i + 1);
  if (!buf) {
    p->oom = true;
    diag_oom(p->d);
    return NULL;
  }
  size_t bn = 0;
  uint32_t part_start = i;
  bool ok = true;
  while (i < e) {
    char c = src[i];
    if (c == '\\') {
      char x = i + 1 < e ? src[i + 1] : 0;
      char r;
      switch (x) {
      case 'n': r = '\n'; break;
      case 't': r = '\t'; break;
      case 'r': r = '\r'; break;
      case '\\': r = '\\'; break;
      case '"': r = '"'; break;
      case '{': r = '{'; break;
      case '}': r = '}'; break;
      default: {
        Span sp = {p->f, i, i + 2};
        diag_error(p->d, sp, "unknown escape '\\%c' in string (use \\n \\t \\\\ \\\" \\{ \\})", x > 32 && x < 127 ? x : '?');
        ok = false;
        r = '?';
      }
      }
      buf[bn++] = r;
      i += 2;
      continue;
    }
    if (c == '{') {
      /* find the matching '}' (nested braces and strings allowed) */
      uint32_t j = i + 1;
      int depth = 1;
      bool in_str = false;
      while (j < e) {
        char d = src[j];
        if (in_str) {
          if (d == '\\') j++;
          else if (d == '"') in_str = false;
        } else if (d == '"') in_str = true;
        else if (d == '{') depth++;
        else if (d == '}' && --depth == 0) break;
        j++;
      }
      if (j >= e) {
        Span sp = {p->f, i, i + 1};
        diag_error(p->d, sp, "unclosed '{' in string interpolation (write \\{ for a brace)");
        return NULL;
      }
      if (bn) {
        Node *lit = node(p, N_STRPART, (Span){p->f, part_start, i});
        if (!lit) return NULL;
        lit->str = arena_strndup(p->a, buf, bn);
        lit->len = bn;
        if (!lit->str || !list_push(p, &parts, lit, NULL)) return NULL;
        bn = 0;
      }
      Node *x = parse_sub_expr(p, i + 1, j);
      if (!x) ok = false;
      else if (!list_push(p, &parts, x, NULL)) return NULL;
      i = j + 1;
      part_start = i;
      continue;
    }
    if (c == '}') {
      Span sp = {p->f, i, i + 1};
      diag_error(p->d, sp, "unmatched '}' in string (write \\} for a brace)");
      ok = false;
    }
    buf[bn++] = c;
    i++;
  }
  if (bn || parts.n == 0) {
    Node *lit = node(p, N_STRPART, (Span){p->f, part_start, e});
    if (!lit) return NULL;
    lit->str = arena_strndup(p->a, buf, bn);
    lit->len = bn;
    if (!lit->str || !list_push(p, &parts, lit, NULL)) return NULL;
  }
  s->items = parts.v;
  s->n = parts.n;
  return ok ? s : NULL;
}

static Node *parse_sub_expr(Parser *p, uint32_t start, uint32_t end) {
  Parser sub;
  memset(&sub, 0, sizeof sub);
  sub.d = p->d;
  sub.a = p->a;
  sub.in = p->in;
  sub.f = p->f;
  sub.depth = p->depth;
  sub.max_depth = p->max_depth;
  sub.n_sum = p->n_sum;
  sub.n_by = p->n_by;
  lex_init(&sub.lx, p->f, p->in, p->a, start, end);
  sub.lx.depth = 1;
  sub.lx.stack[0] = '(';
  fetch(&sub);
  advance(&sub);
  if (check(&sub, TOK_EOF)) {
    Span sp = {p->f, start - 1, end + 1};
    diag_error(p->d, sp, "empty interpolation '{}' in string (write \\{ for a brace)");
    return NULL;
  }
  Node *x = parse_expr(&sub);
  if (sub.oom) p->oom = true;
  if (x && !check(&sub, TOK_EOF)) {
    err_expected(&sub, "'}' to end the interpolation");
    return NULL;
  }
  return x;
}

/* ---- expressions ---------------------------------------------------------------------------- */
/* params -> '(' [NAME ['=' expr] {',' NAME ['=' expr]}] ')' */
static bool parse_params(Parser *p, Node *fn) {
  if (!expect(p, TOK_LPAREN, "to start the parameter list")) return false;
  NodeList l = {.with_names = true};
  while (!check(p, TOK_RPAREN)) {
    if (!check(p, TOK_NAME)) return err_expected(p, "a parameter name");
    Name *nm = p->cur.name;
    for (uint32_t i = 0; i < l.n; i++)
      if (l.names[i] == nm) return diag_error(p->d, tok_span(p, p->cur), "parameter '%s' is listed twice", nm->s);
    advance(p);
    Node *def = NULL;
    if (accept(p, TOK_ASSIGN)) {
      def = parse_expr(p);
      if (!def) return false;
    }
    if (!list_push(p, &l, def, nm)) return false;
    if (!accept(p, TOK_COMMA)) break;
  }
  if (!expect(p, TOK_RPAREN, "to end the parameter list")) return false;
  fn->items = l.v;
  fn->names = l.names;
  fn->n = fn->nnames = l.n;
  return true;
}

/* args -> '(' [arg {',' arg}] ')' ; arg -> [NAME '='] expr */
static Node *parse_call(Parser *p, Node *callee) {
  Token open = p->cur;
  advance(p);
  Node *c = node(p, N_CALL, callee->span);
  if (!c) return NULL;
  c->a = callee;
  c->opspan = tok_span(p, open);
  NodeList l = {.with_names = true};
  bool named_seen = false;
  while (!check(p, TOK_RPAREN)) {
    Name *nm = NULL;
    uint32_t arg_name_start = p->cur.start;
    if (namelike(p->cur) && p->nxt.type == TOK_ASSIGN) {
      nm = p->cur.name;
      for (uint32_t i = 0; i < l.n; i++)
        if (l.names[i] == nm) {
          diag_error(p->d, tok_span(p, p->cur), "argument '%s' is given twice", nm->s);
          return NULL;
        }
      advance(p);
      advance(p);
      named_seen = true;
    } else if (named_seen) {
      diag_error(p->d, tok_span(p, p->cur), "positional argument after a named argument");
      return NULL;
    }
    Node *x = parse_expr(p);
    if (!x || !list_push(p, &l, x, nm)) return NULL;
    if (nm) x->span.start = arg_name_start; /* errors about a named argument show `name = value` */
    if (!accept(p, TOK_COMMA)) break;
  }
  if (!check(p, TOK_RPAREN)) {
    char w[96];
    int line, col;
    diag_loc(tok_span(p, open), &line, &col);
    snprintf(w, sizeof w, "')' (to close '(' at line %d)", line);
    err_expected(p, w);
    return NULL;
  }
  c->span = join(c->span, tok_span(p, p->cur));
  advance(p);
  c->items = l.v;
  c->names = l.names;
  c->n = c->nnames = l.n;
  return c;
}

/* sum '(' NAME 'in' expr ':' expr ')' */
static Node *parse_sum(Parser *p) {
  Token s = p->cur;
  advance(p); /* sum */
  advance(p); /* ( */
  Node *n = node(p, N_SUM, tok_span(p, s));
  if (!n) return NULL;
  n->name = p->cur.name;
  advance(p); /* NAME */
  advance(p); /* in */
  n->a = parse_expr(p);
  if (!n->a) return NULL;
  if (!expect(p, TOK_COLON, "after the set in sum(x in set: ...)")) return NULL;
  n->b = parse_expr(p);
  if (!n->b) return NULL;
  n->span = join(n->span, tok_span(p, p->cur));
  if (!expect(p, TOK_RPAREN, "to close 'sum('")) return NULL;
  return n;
}

static Node *parse_record(Parser *p);

static Node *parse_primary(Parser *p) {
  Token t = p->cur;
  Span sp = tok_span(p, t);
  switch (t.type) {
  case TOK_NUMBER: {
    advance(p);
    Node *n = node(p, N_NUM, sp);
    if (!n) return NULL;
    n->num = t.num;
    if (check(p, TOK_NAME) && !p->cur.name->unit) {
      if (!p->quiet)
        diag_error(p->d, tok_span(p, p->cur), "unknown unit '%.60s'", p->cur.name->s);
      return NULL;
    }
    if (is_unit_tok(p->cur)) {
      n->unit = parse_unit(p, false);
      if (!n->unit) return NULL;
      n->span.end = p->prev_end;
    }
    return n;
  }
  case TOK_STRING: return parse_string(p);
  case TOK_TRUE:
  case TOK_FALSE: {
    advance(p);
    Node *n = node(p, N_BOOL, sp);
    if (n) n->num = t.type == TOK_TRUE;
    return n;
  }
  case TOK_NAME: {
    if (t.name == p->n_sum && p->nxt.type == TOK_LPAREN) {
      /* sum(NAME in ...) needs two more tokens of lookahead: peek by scanning the source */
      const char *s = p->f->text;
      uint32_t i = p->nxt.end;
      while (i < p->lx.end && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) i++;
      uint32_t ns = i;
      while (i < p->lx.end && ((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= 'A' && s[i] <= 'Z') || s[i] == '_' || (s[i] >= '0' && s[i] <= '9'))) i++;
      uint32_t ne = i;
      while (i < p->lx.end && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) i++;
      if (ne > ns && !(s[ns] >= '0' && s[ns] <= '9') && i + 2 <= p->lx.end && s[i] == 'i' && s[i + 1] == 'n' &&
          (i + 2 == p->lx.end || !((s[i + 2] >= 'a' && s[i + 2] <= 'z') || (s[i + 2] >= 'A' && s[i + 2] <= 'Z') || s[i + 2] == '_' || (s[i + 2] >= '0' && s[i + 2] <= '9')))) {
        /* re-lex: consume 'sum', '(' then NAME, 'in' through the normal path */
        return parse_sum(p);
      }
    }
    advance(p);
    Node *n = node(p, N_NAME, sp);
    if (n) n->name = t.name;
    return n;
  }
  case TOK_LPAREN: {
    advance(p);
    Node *x = parse_expr(p);
    if (!x) return NULL;
    if (!check(p, TOK_RPAREN)) {
      char w[96];
      int line, col;
      diag_loc(sp, &line, &col);
      snprintf(w, sizeof w, "')' (to close '(' at line %d)", line);
      err_expected(p, w);
      return NULL;
    }
    advance(p);
    return x;
  }
  case TOK_LBRACKET: {
    advance(p);
    NodeList l = {0};
    Node *lst = node(p, N_LIST, sp);
    if (!lst) return NULL;
    if (!check(p, TOK_RBRACKET)) {
      Node *first = parse_expr(p);
      if (!first) return NULL;
      if (check(p, TOK_FOR)) { /* [elem for NAME in iter if cond] */
        advance(p);
        Node *c = node(p, N_COMPREH, sp);
        if (!c) return NULL;
        c->a = first;
        if (!check(p, TOK_NAME)) {
          err_expected(p, "a loop variable name after 'for'");
          return NULL;
        }
        c->name = p->cur.name;
        advance(p);
        if (!expect(p, TOK_IN, "after the loop variable")) return NULL;
        c->b = parse_expr(p);
        if (!c->b) return NULL;
        if (accept(p, TOK_IF)) {
          c->c = parse_expr(p);
          if (!c->c) return NULL;
        }
        lst = c;
      } else {
        if (!list_push(p, &l, first, NULL)) return NULL;
        while (accept(p, TOK_COMMA)) {
          if (check(p, TOK_RBRACKET)) break;
          Node *x = parse_expr(p);
          if (!x || !list_push(p, &l, x, NULL)) return NULL;
        }
      }
    }
    if (!check(p, TOK_RBRACKET)) {
      char w[96];
      int line, col;
      diag_loc(sp, &line, &col);
      snprintf(w, sizeof w, "']' (to close '[' at line %d)", line);
      err_expected(p, w);
      return NULL;
    }
    lst->span = join(sp, tok_span(p, p->cur));
    advance(p);
    if (lst->kind == N_LIST) {
      lst->items = l.v;
      lst->n = l.n;
    }
    return lst;
  }
  case TOK_LBRACE: return parse_record(p);
  case TOK_IF: {
    advance(p);
    Node *n = node(p, N_IF, sp);
    if (!n || !(n->a = parse_expr(p))) return NULL;
    skip_newlines(p);
    if (!expect(p, TOK_THEN, "after the condition of 'if'")) return NULL;
    skip_newlines(p);
    if (!(n->b = parse_expr(p))) return NULL;
    if (check(p, TOK_NEWLINE) && p->nxt.type == TOK_ELSE) advance(p);
    if (!expect(p, TOK_ELSE, "('if' expressions need both 'then' and 'else')")) return NULL;
    skip_newlines(p);
    if (!(n->c = parse_expr(p))) return NULL;
    n->span = join(sp, n->c->span);
    return n;
  }
  case TOK_FN: {
    advance(p);
    Node *n = node(p, N_LAMBDA, sp);
    if (!n || !parse_params(p, n)) return NULL;
    if (!expect(p, TOK_ARROW, "after the parameters of 'fn' (fn(x) => ...)")) return NULL;
    skip_newlines(p);
    if (!(n->a = parse_expr(p))) return NULL;
    n->span = join(sp, n->a->span);
    return n;
  }
  default:
    err_expected(p, "an expression");
    return NULL;
  }
}

static Node *parse_postfix(Parser *p) {
  Node *x = parse_primary(p);
  while (x) {
    if (check(p, TOK_LPAREN)) {
      x = parse_call(p, x);
    } else if (check(p, TOK_LBRACKET)) {
      Token open = p->cur;
      advance(p);
      Node *ix = node(p, N_INDEX, x->span);
      if (!ix) return NULL;
      ix->a = x;
      ix->opspan = tok_span(p, open);
      if (!(ix->b = parse_expr(p))) return NULL;
      ix->span = join(x->span, tok_span(p, p->cur));
      if (!expect(p, TOK_RBRACKET, "to close the index")) return NULL;
      x = ix;
    } else if (check(p, TOK_DOT)) {
      advance(p);
      if (!namelike(p->cur)) {
        err_expected(p, "a field name after '.'");
        return NULL;
      }
      Node *f = node(p, N_FIELD, join(x->span, tok_span(p, p->cur)));
      if (!f) return NULL;
      f->a = x;
      f->name = p->cur.name;
      f->opspan = tok_span(p, p->cur);
      advance(p);
      x = f;
    } else {
      break;
    }
  }
  return x;
}

static Node *parse_unary(Parser *p);

/* pow -> postfix ['^' unary]   (right associative) */
static Node *parse_pow(Parser *p) {
  Node *x = parse_postfix(p);
  if (!x || !check(p, TOK_CARET)) return x;
  Token op = p->cur;
  advance(p);
  skip_newlines(p);
  if (!enter(p)) return NULL;
  Node *y = parse_unary(p);
  p->depth--;
  if (!y) return NULL;
  Node *b = node(p, N_BINARY, join(x->span, y->span));
  if (!b) return NULL;
  b->op = TOK_CARET;
  b->opspan = tok_span(p, op);
  b->a = x;
  b->b = y;
  return b;
}

static Node *parse_unary(Parser *p) {
  if (check(p, TOK_MINUS) || check(p, TOK_PLUS)) {
    Token op = p->cur;
    advance(p);
    if (!enter(p)) return NULL;
    Node *x = parse_unary(p);
    p->depth--;
    if (!x) return NULL;
    if (op.type == TOK_PLUS) return x;
    Node *u = node(p, N_UNARY, join(tok_span(p, op), x->span));
    if (!u) return NULL;
    u->op = TOK_MINUS;
    u->opspan = tok_span(p, op);
    u->a = x;
    return u;
  }
  return parse_pow(p);
}

static Node *binary(Parser *p, Token op, Node *x, Node *y) {
  Node *b = node(p, N_BINARY, join(x->span, y->span));
  if (!b) return NULL;
  b->op = op.type;
  b->opspan = tok_span(p, op);
  b->a = x;
  b->b = y;
  return b;
}

static Node *parse_mul(Parser *p) {
  Node *x = parse_unary(p);
  while (x && (check(p, TOK_STAR) || check(p, TOK_SLASH))) {
    Token op = p->cur;
    advance(p);
    skip_newlines(p);
    Node *y = parse_unary(p);
    x = y ? binary(p, op, x, y) : NULL;
  }
  return x;
}

static Node *parse_add(Parser *p) {
  Node *x = parse_mul(p);
  while (x && (check(p, TOK_PLUS) || check(p, TOK_MINUS))) {
    Token op = p->cur;
    advance(p);
    skip_newlines(p);
    Node *y = parse_mul(p);
    x = y ? binary(p, op, x, y) : NULL;
  }
  return x;
}

static bool is_cmp(TokType t) { return t >= TOK_EQ && t <= TOK_GE; }

static Node *parse_cmp(Parser *p) {
  Node *x = parse_add(p);
  if (x && is_cmp(p->cur.type)) {
    Token op = p->cur;
    advance(p);
    skip_newlines(p);
    Node *y = parse_add(p);
    x = y ? binary(p, op, x, y) : NULL;
    if (x && is_cmp(p->cur.type)) {
      diag_error(p->d, tok_span(p, p->cur), "comparisons do not chain; write (a < b) and (b < c)");
      return NULL;
    }
  }
  return x;
}

static Node *parse_not(Parser *p) {
  if (check(p, TOK_NOT)) {
    Token op = p->cur;
    advance(p);
    if (!enter(p)) return NULL;
    Node *x = parse_not(p);
    p->depth--;
    if (!x) return NULL;
    Node *u = node(p, N_UNARY, join(tok_span(p, op), x->span));
    if (!u) return NULL;
    u->op = TOK_NOT;
    u->opspan = tok_span(p, op);
    u->a = x;
    return u;
  }
  return parse_cmp(p);
}

static Node *parse_and(Parser *p) {
  Node *x = parse_not(p);
  while (x && check(p, TOK_AND)) {
    Token op = p->cur;
    advance(p);
    skip_newlines(p);
    Node *y = parse_not(p);
    x = y ? binary(p, op, x, y) : NULL;
  }
  return x;
}

static Node *parse_or(Parser *p) {
  Node *x = parse_and(p);
  while (x && check(p, TOK_OR)) {
    Token op = p->cur;
    advance(p);
    skip_newlines(p);
    Node *y = parse_and(p);
    x = y ? binary(p, op, x, y) : NULL;
  }
  return x;
}

/* expr -> or ['in' unit] */
static Node *parse_expr(Parser *p) {
  if (!enter(p)) return NULL;
  Node *x = parse_or(p);
  if (x && check(p, TOK_IN)) {
    Token op = p->cur;
    advance(p);
    Node *c = node(p, N_CONVERT, x->span);
    if (!c) return NULL;
    c->a = x;
    c->opspan = tok_span(p, op);
    c->unit = parse_unit(p, true);
    if (!c->unit) x = NULL;
    else {
      c->span = join(x->span, (Span){p->f, op.start, p->prev_end});
      x = c;
    }
  }
  p->depth--;
  return x;
}

/* ---- statements and blocks ------------------------------------------------------------------ */
/* Skip to the end of the current line (at this bracket depth) or to the '}' closing the
 * enclosing block, without consuming that '}'. */
static void synchronize(Parser *p) {
  int depth = 0;
  while (!check(p, TOK_EOF)) {
    if (depth == 0 && check(p, TOK_NEWLINE)) {
      advance(p);
      return;
    }
    if (check(p, TOK_LBRACE) || check(p, TOK_LPAREN) || check(p, TOK_LBRACKET)) depth++;
    if (check(p, TOK_RBRACE) || check(p, TOK_RPAREN) || check(p, TOK_RBRACKET)) {
      if (depth == 0) {
        if (check(p, TOK_RBRACE)) return;
      } else {
        depth--;
      }
    }
    advance(p);
  }
}

static bool end_of_item(Parser *p) {
  if (check(p, TOK_NEWLINE)) {
    advance(p);
    return true;
  }
  if (check(p, TOK_RBRACE) || check(p, TOK_EOF)) return true;
  err_expected(p, "end of line");
  return false;
}

static Node *parse_item(Parser *p, bool in_record);
static Node *parse_stmt(Parser *p);

/* items up to the closing '}' of opener (already consumed the '{'). */
static bool parse_body(Parser *p, Node *owner, Token open, const char *what, bool stmts, bool in_record) {
  NodeList l = {0};
  skip_newlines(p);
  while (!check(p, TOK_RBRACE) && !check(p, TOK_EOF) && !p->oom && !p->d->stopped) {
    if (!in_record) p->quiet = false;
    Node *it = stmts ? parse_stmt(p) : parse_item(p, in_record);
    if (it) {
      if (!list_push(p, &l, it, NULL)) return false;
      if (in_record && accept(p, TOK_COMMA)) {
        skip_newlines(p);
        continue;
      }
      if (!end_of_item(p)) synchronize(p);
    } else {
      synchronize(p);
    }
    skip_newlines(p);
  }
  owner->items = l.v;
  owner->n = l.n;
  if (!check(p, TOK_RBRACE)) {
    char w[128];
    int line, col;
    diag_loc(tok_span(p, open), &line, &col);
    snprintf(w, sizeof w, "'}' (to close '%s' at line %d)", what, line);
    if (!p->oom && !p->d->stopped) err_expected(p, w);
    return false;
  }
  owner->span = join(owner->span, tok_span(p, p->cur));
  advance(p);
  return true;
}

static Node *parse_record(Parser *p) {
  Token open = p->cur;
  advance(p);
  Node *r = node(p, N_RECORD, tok_span(p, open));
  if (!r) return NULL;
  if (!enter(p)) return NULL;
  bool saved = p->report;
  p->report = false;
  bool ok = parse_body(p, r, open, "{", false, true);
  p->report = saved;
  p->depth--;
  return ok ? r : NULL;
}

/* let NAME = expr */
static Node *parse_let(Parser *p) {
  Token kw = p->cur;
  advance(p);
  if (!check(p, TOK_NAME)) {
    err_expected(p, "a name after 'let'");
    return NULL;
  }
  Node *n = node(p, S_LET, tok_span(p, kw));
  if (!n) return NULL;
  n->name = p->cur.name;
  n->opspan = tok_span(p, p->cur);
  advance(p);
  if (!expect(p, TOK_ASSIGN, "after the name in 'let'")) return NULL;
  skip_newlines(p);
  if (!(n->a = parse_expr(p))) return NULL;
  n->span = join(n->span, n->a->span);
  return n;
}

/* fn NAME params = expr */
static Node *parse_fn(Parser *p) {
  Token kw = p->cur;
  advance(p);
  if (!check(p, TOK_NAME)) {
    err_expected(p, "a function name after 'fn'");
    return NULL;
  }
  Node *n = node(p, S_FN, tok_span(p, kw));
  if (!n) return NULL;
  n->name = p->cur.name;
  n->opspan = tok_span(p, p->cur);
  advance(p);
  if (!parse_params(p, n)) return NULL;
  if (!expect(p, TOK_ASSIGN, "after the parameters (fn name(x) = ...)")) return NULL;
  skip_newlines(p);
  Node *body = parse_expr(p);
  if (!body) return NULL;
  n->a = body;
  n->span = join(n->span, body->span);
  return n;
}

/* item -> let | fn | path '=' expr | NAME expr ['by' NAME]   (inside blocks and records) */
static Node *parse_item(Parser *p, bool in_record) {
  if (check(p, TOK_LET)) return parse_let(p);
  if (check(p, TOK_FN) && p->nxt.type == TOK_NAME) return parse_fn(p);
  if (!check(p, TOK_NAME) && !(is_decl_kw(p->cur.type) && (p->nxt.type == TOK_ASSIGN || p->nxt.type == TOK_DOT))) {
    err_expected(p, in_record ? "a field name" : "a field name, 'let' or 'fn'");
    return NULL;
  }
  Token first = p->cur;
  if (!in_record && !p->report && p->nxt.type != TOK_ASSIGN && p->nxt.type != TOK_DOT) {
    char w[96];
    advance(p);
    snprintf(w, sizeof w, "'=' after the field name '%.40s'", first.name->s);
    err_expected(p, w);
    return NULL;
  }
  if (!in_record && p->nxt.type != TOK_ASSIGN && p->nxt.type != TOK_DOT && p->nxt.type != TOK_NEWLINE) {
    /* directive: table grf(peak, impulse) by condition */
    advance(p);
    Node *d = node(p, S_DIRECTIVE, tok_span(p, first));
    if (!d) return NULL;
    d->name = first.name;
    if (!(d->a = parse_expr(p))) return NULL;
    d->span = join(d->span, d->a->span);
    if (check(p, TOK_NAME) && p->cur.name == p->n_by) {
      advance(p);
      if (!namelike(p->cur)) {
        err_expected(p, "a name after 'by' (condition, subject or trial)");
        return NULL;
      }
      d->b = node(p, N_NAME, tok_span(p, p->cur));
      if (!d->b) return NULL;
      d->b->name = p->cur.name;
      d->span = join(d->span, tok_span(p, p->cur));
      advance(p);
    }
    return d;
  }
  Node *f = node(p, S_FIELD, tok_span(p, first));
  if (!f) return NULL;
  NodeList path = {.with_names = true};
  for (;;) {
    if (!namelike(p->cur)) {
      err_expected(p, "a field name after '.'");
      return NULL;
    }
    if (path.n >= (uint32_t)p->max_depth) {
      diag_error(p->d, tok_span(p, first), "field path too long (limit %d)", p->max_depth);
      return NULL;
    }
    if (!list_push(p, &path, NULL, p->cur.name)) return NULL;
    f->opspan = join(tok_span(p, first), tok_span(p, p->cur));
    advance(p);
    if (!accept(p, TOK_DOT)) break;
  }
  f->names = path.names;
  f->nnames = path.n;
  f->name = path.names[0];
  if (!check(p, TOK_ASSIGN)) {
    char w[96];
    snprintf(w, sizeof w, "'=' after the field name '%.40s'", f->names[f->nnames - 1]->s);
    err_expected(p, w);
    return NULL;
  }
  advance(p);
  skip_newlines(p);
  if (!(f->a = parse_expr(p))) return NULL;
  f->span = join(f->span, f->a->span);
  return f;
}

static int block_kind(TokType t) {
  switch (t) {
  case TOK_SUBJECT: return HL_BLOCK_SUBJECT;
  case TOK_MODEL: return HL_BLOCK_MODEL;
  case TOK_CONDITION: return HL_BLOCK_CONDITION;
  case TOK_TRIALS: return HL_BLOCK_TRIALS;
  case TOK_PROBLEM: return HL_BLOCK_PROBLEM;
  case TOK_ADAPTATION: return HL_BLOCK_ADAPTATION;
  case TOK_REPORT: return HL_BLOCK_REPORT;
  default: return 0;
  }
}

/* block -> KIND (NAME | STRING) ['extends' expr] '{' items '}' */
static Node *parse_block(Parser *p) {
  Token kw = p->cur;
  advance(p);
  Node *b = node(p, S_BLOCK, tok_span(p, kw));
  if (!b) return NULL;
  b->op = block_kind(kw.type);
  if (check(p, TOK_NAME)) {
    b->name = p->cur.name;
    b->opspan = tok_span(p, p->cur);
    advance(p);
  } else if (check(p, TOK_STRING)) {
    b->opspan = tok_span(p, p->cur);
    if (!(b->c = parse_string(p))) return NULL;
  } else {
    char w[96];
    snprintf(w, sizeof w, "a name or a string naming the %s", lex_tok_name(kw.type));
    err_expected(p, w);
    return NULL;
  }
  if (accept(p, TOK_EXTENDS)) {
    if (!check(p, TOK_NAME)) {
      err_expected(p, "the name of the block to extend after 'extends'");
      return NULL;
    }
    if (!(b->a = parse_postfix(p))) return NULL;
  }
  if (!check(p, TOK_LBRACE)) {
    char w[96];
    snprintf(w, sizeof w, "'{' to start the %s block", kw.name->s);
    err_expected(p, w);
    return NULL;
  }
  Token open = p->cur;
  advance(p);
  if (!enter(p)) return NULL;
  bool saved = p->report;
  p->report = b->op == HL_BLOCK_REPORT;
  bool ok = parse_body(p, b, open, kw.name->s, false, false);
  p->report = saved;
  p->depth--;
  return ok ? b : NULL;
}

/* stmt -> import | let | fn | for | block */
static Node *parse_stmt(Parser *p) {
  Token t = p->cur;
  switch (t.type) {
  case TOK_LET: return parse_let(p);
  case TOK_FN: return parse_fn(p);
  case TOK_IMPORT: {
    advance(p);
    Node *n = node(p, S_IMPORT, tok_span(p, t));
    if (!n) return NULL;
    if (!check(p, TOK_STRING)) {
      err_expected(p, "a quoted path after 'import'");
      return NULL;
    }
    Node *s = parse_string(p);
    if (!s) return NULL;
    if (s->n != 1 || s->items[0]->kind != N_STRPART) {
      diag_error(p->d, s->span, "an import path cannot use interpolation");
      return NULL;
    }
    n->str = s->items[0]->str;
    n->len = s->items[0]->len;
    n->opspan = s->span;
    n->span = join(n->span, s->span);
    if (accept(p, TOK_AS)) {
      if (!check(p, TOK_NAME)) {
        err_expected(p, "a name after 'as'");
        return NULL;
      }
      n->name = p->cur.name;
      n->b = node(p, N_NAME, tok_span(p, p->cur));
      if (!n->b) return NULL;
      n->span = join(n->span, tok_span(p, p->cur));
      advance(p);
    }
    return n;
  }
  case TOK_FOR: {
    advance(p);
    Node *n = node(p, S_FOR, tok_span(p, t));
    if (!n) return NULL;
    if (!check(p, TOK_NAME)) {
      err_expected(p, "a loop variable name after 'for'");
      return NULL;
    }
    n->name = p->cur.name;
    n->opspan = tok_span(p, p->cur);
    advance(p);
    if (!expect(p, TOK_IN, "after the loop variable")) return NULL;
    if (!(n->a = parse_expr(p))) return NULL;
    if (!check(p, TOK_LBRACE)) {
      err_expected(p, "'{' to start the body of 'for'");
      return NULL;
    }
    Token open = p->cur;
    advance(p);
    if (!enter(p)) return NULL;
    bool ok = parse_body(p, n, open, "for", true, false);
    p->depth--;
    return ok ? n : NULL;
  }
  default:
    if (block_kind(t.type)) return parse_block(p);
    err_expected(p, "a declaration (import, let, fn, for, subject, model, condition, trials, problem, adaptation, report)");
    return NULL;
  }
}

bool parse_file(const SrcFile *f, Interner *in, Arena *a, Diag *d, int max_depth, int flags, Ast *out) {
  Parser p;
  memset(&p, 0, sizeof p);
  p.d = d;
  p.a = a;
  p.in = in;
  p.f = f;
  p.max_depth = max_depth;
  p.n_sum = intern(in, "sum", 3);
  p.n_by = intern(in, "by", 2);
  if (!p.n_sum || !p.n_by) return diag_oom(d);
  lex_init(&p.lx, f, in, a, 0, (uint32_t)f->len);
  fetch(&p);
  advance(&p);
  NodeList l = {0};
  out->foreign = false;
  int start = d->nerrors;
  uint32_t k = 0; /* statements begun */
  skip_newlines(&p);
  while (!check(&p, TOK_EOF) && !p.oom && !d->stopped) {
    if (k++ == 1 && (flags & PARSE_STOP_FOREIGN) && d->nerrors > start) break; /* the first failed */
    p.quiet = false;
    if (check(&p, TOK_RBRACE)) {
      diag_error(d, tok_span(&p, p.cur), "unmatched '}'");
      advance(&p);
      skip_newlines(&p);
      continue;
    }
    Node *s = parse_stmt(&p);
    if (s) {
      if (!list_push(&p, &l, s, NULL)) break;
      if (!end_of_item(&p)) synchronize(&p);
    } else {
      synchronize(&p);
    }
    if (check(&p, TOK_RBRACE)) {
      diag_error(d, tok_span(&p, p.cur), "unmatched '}'");
      advance(&p);
    }
    skip_newlines(&p);
  }
  /* stopped after the first statement, or the file had only that one, and it failed */
  out->foreign = (flags & PARSE_STOP_FOREIGN) && k == (check(&p, TOK_EOF) ? 1u : 2u) && d->nerrors > start;
  out->stmts = l.v;
  out->n = l.n;
  return !p.oom;
}
