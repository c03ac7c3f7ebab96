/* sx.c: expression graph — hash-consed nodes, simplification at build, scalar and vector ops. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "sx_impl.h"

const SxOpInfo sx_op_info[SX_OP_COUNT] = {
    {0, 0, 0, 0, 0, 0, 0, "CONST"},
    {0, 0, 0, 0, 0, 0, 0, "SYM"},
#define SX_OP_INFO(nm, ar, ex, d1a, d1b, d2aa, d2ab, d2bb, comm) \
  {ar, d1a, d1b, d2aa, d2ab, d2bb, comm, #nm},
    SX_OP_LIST(SX_OP_INFO)
#undef SX_OP_INFO
};

double sx_op_eval(int op, double a, double b) {
  (void)b;
  switch (op) {
#define SX_OP_EVAL(nm, ar, ex, d1a, d1b, d2aa, d2ab, d2bb, comm) \
  case SX_OP_##nm:                                              \
    return ex;
    SX_OP_LIST(SX_OP_EVAL)
#undef SX_OP_EVAL
  }
  return NAN;
}

/* ---- graph -------------------------------------------------------------------------------- */
SxGraph *sx_graph_new(void) {
  SxGraph *g = hl_calloc(1, sizeof *g);
  if (!g) return NULL;
  arena_init(&g->arena);
  g->cap = 256;
  g->tabcap = 512;
  g->node = hl_malloc(g->cap * sizeof *g->node);
  g->tab = hl_malloc(g->tabcap * sizeof *g->tab);
  if (!g->node || !g->tab) return sx_graph_free(g);
  memset(g->tab, 0xff, g->tabcap * sizeof *g->tab);
  return g;
}

SxGraph *sx_graph_free(SxGraph *g) {
  if (!g) return NULL;
  hl_free(g->node);
  hl_free(g->tab);
  hl_free(g->symname);
  arena_free(&g->arena);
  hl_free(g);
  return NULL;
}

int sx_graph_status(const SxGraph *g) { return g ? g->status : HL_ERR_INPUT; }
const char *sx_graph_error(const SxGraph *g) { return g ? g->err : "no graph"; }
uint32_t sx_graph_size(const SxGraph *g) { return g ? g->n : 0; }
size_t sx_graph_bytes(const SxGraph *g) {
  if (!g) return 0;
  return sizeof *g + (size_t)g->cap * sizeof *g->node + (size_t)g->tabcap * sizeof *g->tab +
         (size_t)g->symcap * sizeof *g->symname + g->arena.total;
}

void sx_graph_fail(SxGraph *g, int status, const char *msg) {
  if (!g || g->status) return;
  g->status = status;
  snprintf(g->err, sizeof g->err, "%s", msg);
}

static uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

static uint32_t node_hash(uint32_t op, uint32_t a, uint32_t b) {
  return (uint32_t)mix64(((uint64_t)a << 32 | b) ^ ((uint64_t)op * 0x9e3779b97f4a7c15ULL));
}

static int grow_table(SxGraph *g) {
  uint32_t cap = g->tabcap * 2;
  uint32_t *t = hl_malloc((size_t)cap * sizeof *t);
  if (!t) return HL_ERR_NOMEM;
  memset(t, 0xff, (size_t)cap * sizeof *t);
  for (uint32_t k = 0; k < g->tabcap; k++) {
    uint32_t id = g->tab[k];
    if (id == SX_NONE) continue;
    const SxNode *nd = &g->node[id];
    uint32_t h = node_hash(nd->op, nd->a, nd->b) & (cap - 1);
    while (t[h] != SX_NONE) h = (h + 1) & (cap - 1);
    t[h] = id;
  }
  hl_free(g->tab);
  g->tab = t;
  g->tabcap = cap;
  return 0;
}

/* Append a node without hashing (symbols) or after a failed lookup. */
static uint32_t push_node(SxGraph *g, uint32_t op, uint32_t a, uint32_t b) {
  if (g->n == g->cap) {
    if (g->cap >= 0x7fffffffu) {
      sx_graph_fail(g, HL_ERR_NOMEM, "expression graph is full (2^31 nodes)");
      return SX_NONE;
    }
    uint32_t cap = g->cap * 2;
    SxNode *nd = hl_realloc(g->node, (size_t)cap * sizeof *nd);
    if (!nd) {
      sx_graph_fail(g, HL_ERR_NOMEM, "out of memory growing the expression graph");
      return SX_NONE;
    }
    g->node = nd;
    g->cap = cap;
  }
  SxNode *nd = &g->node[g->n];
  nd->op = op;
  nd->a = a;
  nd->b = b;
  return g->n++;
}

/* Find (op, a, b) or add it: this is common-subexpression elimination by construction. */
static uint32_t intern(SxGraph *g, uint32_t op, uint32_t a, uint32_t b) {
  if (2 * (g->n + 1) > g->tabcap && grow_table(g)) {
    sx_graph_fail(g, HL_ERR_NOMEM, "out of memory growing the node hash table");
    return SX_NONE;
  }
  uint32_t mask = g->tabcap - 1, h = node_hash(op, a, b) & mask;
  for (;;) {
    uint32_t id = g->tab[h];
    if (id == SX_NONE) break;
    const SxNode *nd = &g->node[id];
    if (nd->op == op && nd->a == a && nd->b == b) return id;
    h = (h + 1) & mask;
  }
  uint32_t id = push_node(g, op, a, b);
  if (id != SX_NONE) g->tab[h] = id;
  return id;
}

static uint32_t const_id(SxGraph *g, double v) {
  uint64_t u;
  memcpy(&u, &v, sizeof u);
  return intern(g, SX_OP_CONST, (uint32_t)u, (uint32_t)(u >> 32));
}

static int is_c(const SxGraph *g, uint32_t id, double *v) {
  if (g->node[id].op != SX_OP_CONST) return 0;
  *v = sx_node_const(&g->node[id]);
  return 1;
}
static int is_op(const SxGraph *g, uint32_t id, uint32_t op) { return g->node[id].op == op; }

/* Build op(a, b) with simplification. Every rule keeps the value for finite operands; the ones
 * that could differ for inf/NaN (x*0, x-x, 0/x, x/x) follow CasADi in trusting model values to
 * be finite: without them derivative graphs would be full of structural-zero products. Branch
 * selection never relies on x*0 (if_else uses IFZ), so a NaN in an unused branch stays out. */
Sx sx_node(SxGraph *g, uint32_t op, uint32_t a, uint32_t b) {
  if (!g || g->status) return sx_mk(g, SX_NONE);
  if (a >= g->n || b >= g->n) {
    sx_graph_fail(g, HL_ERR_GRAPH, "operand is not a node of this graph");
    return sx_mk(g, SX_NONE);
  }
  const SxOpInfo *oi = &sx_op_info[op];
  if (oi->arity == 1) b = a;
  double va = 0, vb = 0;
  int ca = is_c(g, a, &va), cb = is_c(g, b, &vb);
  if (ca && cb) return sx_mk(g, const_id(g, sx_op_eval((int)op, va, vb)));
  switch (op) {
  case SX_OP_ADD:
    if (ca && va == 0) return sx_mk(g, b); /* 0 + x = x (sign of -0 aside) */
    if (cb && vb == 0) return sx_mk(g, a);
    if (is_op(g, b, SX_OP_NEG)) return sx_node(g, SX_OP_SUB, a, g->node[b].a); /* a + -c */
    if (is_op(g, a, SX_OP_NEG)) return sx_node(g, SX_OP_SUB, b, g->node[a].a);
    if (a == b) return sx_node(g, SX_OP_MUL, const_id(g, 2.0), a); /* exact */
    break;
  case SX_OP_SUB:
    if (cb && vb == 0) return sx_mk(g, a);
    if (ca && va == 0) return sx_node(g, SX_OP_NEG, b, b);
    if (a == b) return sx_mk(g, const_id(g, 0.0)); /* x - x: finite x */
    if (is_op(g, b, SX_OP_NEG)) return sx_node(g, SX_OP_ADD, a, g->node[b].a);
    break;
  case SX_OP_MUL:
    if ((ca && va == 0) || (cb && vb == 0)) return sx_mk(g, const_id(g, 0.0)); /* finite x */
    if (ca && va == 1) return sx_mk(g, b);
    if (cb && vb == 1) return sx_mk(g, a);
    if (ca && va == -1) return sx_node(g, SX_OP_NEG, b, b);
    if (cb && vb == -1) return sx_node(g, SX_OP_NEG, a, a);
    if (a == b) return sx_node(g, SX_OP_SQ, a, a);
    if (is_op(g, a, SX_OP_NEG) && is_op(g, b, SX_OP_NEG)) /* (-x)(-y) = xy exactly */
      return sx_node(g, SX_OP_MUL, g->node[a].a, g->node[b].a);
    break;
  case SX_OP_DIV:
    if (cb && vb == 1) return sx_mk(g, a);
    if (cb && vb == -1) return sx_node(g, SX_OP_NEG, a, a);
    if (ca && va == 0) return sx_mk(g, const_id(g, 0.0)); /* 0 / x: x nonzero */
    if (a == b) return sx_mk(g, const_id(g, 1.0));
    break;
  case SX_OP_NEG:
    if (is_op(g, a, SX_OP_NEG)) return sx_mk(g, g->node[a].a); /* --x = x */
    if (is_op(g, a, SX_OP_SUB)) return sx_node(g, SX_OP_SUB, g->node[a].b, g->node[a].a);
    break;
  case SX_OP_SQ:
    if (is_op(g, a, SX_OP_NEG)) return sx_node(g, SX_OP_SQ, g->node[a].a, g->node[a].a);
    break;
  case SX_OP_FABS:
    if (is_op(g, a, SX_OP_NEG)) return sx_node(g, SX_OP_FABS, g->node[a].a, g->node[a].a);
    if (is_op(g, a, SX_OP_FABS) || is_op(g, a, SX_OP_SQ)) return sx_mk(g, a);
    break;
  case SX_OP_POW:
    if (cb && vb == 0) return sx_mk(g, const_id(g, 1.0)); /* C: pow(x, 0) = 1 for every x */
    if (cb && vb == 1) return sx_mk(g, a);
    if (cb && vb == 2) return sx_node(g, SX_OP_SQ, a, a);
    break;
  case SX_OP_IFZ:
    if (ca) return va != 0 ? sx_mk(g, b) : sx_mk(g, const_id(g, 0.0));
    if (cb && vb == 0) return sx_mk(g, b);
    if (is_op(g, b, SX_OP_IFZ) && g->node[b].a == a) return sx_mk(g, b); /* c ? (c ? x : 0) : 0 */
    break;
  case SX_OP_FMIN:
  case SX_OP_FMAX:
    if (a == b) return sx_mk(g, a);
    break;
  default:
    break;
  }
  if (oi->comm && a > b) {
    uint32_t t = a;
    a = b;
    b = t;
  }
  return sx_mk(g, intern(g, op, a, b));
}

/* ---- leaves ------------------------------------------------------------------------------- */
Sx sx_sym(SxGraph *g, const char *name) {
  if (!g || g->status) return sx_mk(g, SX_NONE);
  if (g->nsym == g->symcap) {
    uint32_t cap = g->symcap ? 2 * g->symcap : 64;
    char **s = hl_realloc(g->symname, (size_t)cap * sizeof *s);
    if (!s) {
      sx_graph_fail(g, HL_ERR_NOMEM, "out of memory adding a symbol");
      return sx_mk(g, SX_NONE);
    }
    g->symname = s;
    g->symcap = cap;
  }
  char *nm = arena_strdup(&g->arena, name ? name : "x");
  if (!nm) {
    sx_graph_fail(g, HL_ERR_NOMEM, "out of memory adding a symbol");
    return sx_mk(g, SX_NONE);
  }
  uint32_t id = push_node(g, SX_OP_SYM, g->nsym, g->nsym);
  if (id == SX_NONE) return sx_mk(g, SX_NONE);
  g->symname[g->nsym++] = nm;
  return sx_mk(g, id);
}

void sx_sym_vec(SxGraph *g, const char *name, uint32_t n, Sx *out) {
  char buf[128];
  for (uint32_t k = 0; k < n; k++) {
    snprintf(buf, sizeof buf, "%s_%u", name ? name : "x", k);
    out[k] = sx_sym(g, buf);
  }
}

Sx sx_num(SxGraph *g, double v) {
  if (!g || g->status) return sx_mk(g, SX_NONE);
  return sx_mk(g, const_id(g, v));
}
Sx sx_c(Sx like, double v) { return sx_num(like.g, v); }

int sx_valid(Sx x) { return x.g && x.id != SX_NONE && x.id < x.g->n; }
int sx_is_const(Sx x, double *value) {
  if (!sx_valid(x) || x.g->node[x.id].op != SX_OP_CONST) return 0;
  if (value) *value = sx_node_const(&x.g->node[x.id]);
  return 1;
}
int sx_is_sym(Sx x) { return sx_valid(x) && x.g->node[x.id].op == SX_OP_SYM; }
const char *sx_sym_name(Sx x) {
  return sx_is_sym(x) ? x.g->symname[x.g->node[x.id].a] : NULL;
}
int sx_equal(Sx x, Sx y) { return sx_valid(x) && x.g == y.g && x.id == y.id; }

/* ---- ops ---------------------------------------------------------------------------------- */
static SxGraph *same(Sx a, Sx b) {
  if (!sx_valid(a) || !sx_valid(b)) {
    if (a.g && !sx_valid(a) && a.id != SX_NONE) sx_graph_fail(a.g, HL_ERR_GRAPH, "invalid expression");
    return NULL;
  }
  if (a.g != b.g) {
    sx_graph_fail(a.g, HL_ERR_GRAPH, "operands come from two different graphs");
    return NULL;
  }
  return a.g;
}
static Sx op1(uint32_t op, Sx a) {
  if (!sx_valid(a)) return sx_mk(a.g, SX_NONE);
  return sx_node(a.g, op, a.id, a.id);
}
static Sx op2(uint32_t op, Sx a, Sx b) {
  SxGraph *g = same(a, b);
  if (!g) return sx_mk(a.g ? a.g : b.g, SX_NONE);
  return sx_node(g, op, a.id, b.id);
}

Sx sx_add(Sx a, Sx b) { return op2(SX_OP_ADD, a, b); }
Sx sx_sub(Sx a, Sx b) { return op2(SX_OP_SUB, a, b); }
Sx sx_mul(Sx a, Sx b) { return op2(SX_OP_MUL, a, b); }
Sx sx_div(Sx a, Sx b) { return op2(SX_OP_DIV, a, b); }
Sx sx_neg(Sx a) { return op1(SX_OP_NEG, a); }
Sx sx_sq(Sx a) { return op1(SX_OP_SQ, a); }
Sx sx_sqrt(Sx a) { return op1(SX_OP_SQRT, a); }
Sx sx_pow(Sx a, Sx b) { return op2(SX_OP_POW, a, b); }
Sx sx_powc(Sx a, double p) { return sx_pow(a, sx_c(a, p)); }
Sx sx_exp(Sx a) { return op1(SX_OP_EXP, a); }
Sx sx_log(Sx a) { return op1(SX_OP_LOG, a); }
Sx sx_sin(Sx a) { return op1(SX_OP_SIN, a); }
Sx sx_cos(Sx a) { return op1(SX_OP_COS, a); }
Sx sx_tan(Sx a) { return op1(SX_OP_TAN, a); }
Sx sx_asin(Sx a) { return op1(SX_OP_ASIN, a); }
Sx sx_acos(Sx a) { return op1(SX_OP_ACOS, a); }
Sx sx_atan(Sx a) { return op1(SX_OP_ATAN, a); }
Sx sx_atan2(Sx y, Sx x) { return op2(SX_OP_ATAN2, y, x); }
Sx sx_sinh(Sx a) { return op1(SX_OP_SINH, a); }
Sx sx_cosh(Sx a) { return op1(SX_OP_COSH, a); }
Sx sx_tanh(Sx a) { return op1(SX_OP_TANH, a); }
Sx sx_asinh(Sx a) { return op1(SX_OP_ASINH, a); }
Sx sx_erf(Sx a) { return op1(SX_OP_ERF, a); }
Sx sx_fabs(Sx a) { return op1(SX_OP_FABS, a); }
Sx sx_sign(Sx a) { return op1(SX_OP_SIGN, a); }
Sx sx_fmin(Sx a, Sx b) { return op2(SX_OP_FMIN, a, b); }
Sx sx_fmax(Sx a, Sx b) { return op2(SX_OP_FMAX, a, b); }
Sx sx_addc(Sx a, double c) { return sx_add(a, sx_c(a, c)); }
Sx sx_mulc(Sx a, double c) { return sx_mul(a, sx_c(a, c)); }
Sx sx_csub(double c, Sx a) { return sx_sub(sx_c(a, c), a); }
Sx sx_cdiv(double c, Sx a) { return sx_div(sx_c(a, c), a); }
Sx sx_lt(Sx a, Sx b) { return op2(SX_OP_LT, a, b); }
Sx sx_le(Sx a, Sx b) { return op2(SX_OP_LE, a, b); }
Sx sx_gt(Sx a, Sx b) { return op2(SX_OP_LT, b, a); }
Sx sx_ge(Sx a, Sx b) { return op2(SX_OP_LE, b, a); }
Sx sx_eq(Sx a, Sx b) { return op2(SX_OP_EQ, a, b); }
Sx sx_ne(Sx a, Sx b) { return op2(SX_OP_NE, a, b); }
Sx sx_not(Sx a) { return op1(SX_OP_NOT, a); }
Sx sx_and(Sx a, Sx b) { return op2(SX_OP_AND, a, b); }
Sx sx_or(Sx a, Sx b) { return op2(SX_OP_OR, a, b); }
Sx sx_if_else_zero(Sx c, Sx a) { return op2(SX_OP_IFZ, c, a); }
Sx sx_if_else(Sx c, Sx a, Sx b) {
  if (sx_equal(a, b)) return a;
  return sx_add(sx_if_else_zero(c, a), sx_if_else_zero(sx_not(c), b));
}

/* Pairwise sum by a binary counter: partial sums of 2^k terms on a small stack, no allocation.
 * The terms are x[k], or x[k] * y[k] when y is given (sx_dot). */
static Sx pairwise_sum(SxGraph *g, uint32_t n, const Sx *x, const Sx *y) {
  Sx st[40];
  uint32_t lev[40];
  int top = 0;
  if (n == 0) return sx_num(g, 0.0);
  for (uint32_t k = 0; k < n; k++) {
    st[top] = y ? sx_mul(x[k], y[k]) : x[k];
    lev[top++] = 0;
    while (top >= 2 && lev[top - 1] == lev[top - 2]) {
      st[top - 2] = sx_add(st[top - 2], st[top - 1]);
      lev[top - 2]++;
      top--;
    }
  }
  while (top >= 2) {
    st[top - 2] = sx_add(st[top - 2], st[top - 1]);
    top--;
  }
  return st[0];
}

Sx sx_sum(SxGraph *g, uint32_t n, const Sx *x) { return pairwise_sum(g, n, x, NULL); }

Sx sx_dot(SxGraph *g, uint32_t n, const Sx *x, const Sx *y) { return pairwise_sum(g, n, x, y); }

int sx_depends(Sx e, Sx s) {
  if (!sx_valid(e) || !sx_is_sym(s) || e.g != s.g) return 0;
  uint32_t *order = NULL;
  long n = sx_topo(e.g, 1, &e.id, &order);
  int dep = 0;
  for (long k = 0; k < n; k++)
    if (order[k] == s.id) dep = 1;
  hl_free(order);
  return dep;
}

/* Post-order DFS with an explicit stack; state 1 = expanded, 2 = emitted. */
long sx_topo(const SxGraph *g, uint32_t nroots, const uint32_t *roots, uint32_t **order) {
  *order = NULL;
  uint8_t *st = hl_calloc(g->n ? g->n : 1, 1);
  size_t cap = 64, top = 0;
  uint32_t *stack = hl_malloc(cap * sizeof *stack);
  uint32_t *out = hl_malloc((size_t)(g->n ? g->n : 1) * sizeof *out);
  long nout = 0;
  if (!st || !stack || !out) goto oom;
  for (uint32_t r = 0; r < nroots; r++) {
    if (roots[r] >= g->n || st[roots[r]]) continue;
    stack[top++] = roots[r];
    while (top) {
      uint32_t v = stack[top - 1];
      if (st[v] == 2) {
        top--;
        continue;
      }
      if (st[v] == 1) {
        st[v] = 2;
        out[nout++] = v;
        top--;
        continue;
      }
      st[v] = 1;
      const SxNode *nd = &g->node[v];
      if (nd->op == SX_OP_CONST || nd->op == SX_OP_SYM) continue;
      if (top + 2 > cap) {
        uint32_t *s2 = hl_realloc(stack, 2 * cap * sizeof *s2);
        if (!s2) goto oom;
        stack = s2;
        cap *= 2;
      }
      if (nd->b != nd->a && !st[nd->b]) stack[top++] = nd->b;
      if (!st[nd->a]) stack[top++] = nd->a;
    }
  }
  hl_free(st);
  hl_free(stack);
  *order = out;
  return nout;
oom:
  hl_free(st);
  hl_free(stack);
  hl_free(out);
  return HL_ERR_NOMEM;
}

/* ---- printing (bounded recursion: deep parts print as @id) ---------------------------------- */
typedef struct {
  char *buf;
  size_t n, len;
} Pr;
static void pr(Pr *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void pr(Pr *p, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  char *dst = p->len < p->n ? p->buf + p->len : NULL;
  size_t room = p->len < p->n ? p->n - p->len : 0;
  int k = vsnprintf(dst, room, fmt, ap);
  va_end(ap);
  if (k > 0) p->len += (size_t)k;
}
static void print_rec(Pr *p, const SxGraph *g, uint32_t id, int depth) {
  const SxNode *nd = &g->node[id];
  if (nd->op == SX_OP_CONST) {
    pr(p, "%.17g", sx_node_const(nd));
    return;
  }
  if (nd->op == SX_OP_SYM) {
    pr(p, "%s", g->symname[nd->a]);
    return;
  }
  if (depth > 24) {
    pr(p, "@%u", id);
    return;
  }
  const char *inf = NULL;
  switch (nd->op) {
  case SX_OP_ADD: inf = "+"; break;
  case SX_OP_SUB: inf = "-"; break;
  case SX_OP_MUL: inf = "*"; break;
  case SX_OP_DIV: inf = "/"; break;
  default: break;
  }
  if (inf) {
    pr(p, "(");
    print_rec(p, g, nd->a, depth + 1);
    pr(p, "%s", inf);
    print_rec(p, g, nd->b, depth + 1);
    pr(p, ")");
    return;
  }
  char lower[16];
  const char *nm = sx_op_info[nd->op].name;
  size_t k = 0;
  for (; nm[k] && k < sizeof lower - 1; k++) lower[k] = (char)(nm[k] >= 'A' && nm[k] <= 'Z' ? nm[k] + 32 : nm[k]);
  lower[k] = 0;
  pr(p, "%s(", lower);
  print_rec(p, g, nd->a, depth + 1);
  if (sx_op_info[nd->op].arity == 2) {
    pr(p, ",");
    print_rec(p, g, nd->b, depth + 1);
  }
  pr(p, ")");
}
size_t sx_print(Sx x, char *buf, size_t n) {
  Pr p = {buf, n, 0};
  if (n) buf[0] = 0;
  if (!sx_valid(x))
    pr(&p, "<invalid>");
  else
    print_rec(&p, x.g, x.id, 0);
  return p.len;
}

/* ---- 3-vectors, rotations, spatial algebra -------------------------------------------------- */
SxV3 sx_v3(Sx x, Sx y, Sx z) {
  SxV3 v = {x, y, z};
  return v;
}
SxV3 sx_v3_num(SxGraph *g, double x, double y, double z) {
  return sx_v3(sx_num(g, x), sx_num(g, y), sx_num(g, z));
}
SxV3 sx_v3_zero(SxGraph *g) { return sx_v3_num(g, 0, 0, 0); }
SxV3 sx_v3_add(SxV3 a, SxV3 b) { return sx_v3(sx_add(a.x, b.x), sx_add(a.y, b.y), sx_add(a.z, b.z)); }
SxV3 sx_v3_sub(SxV3 a, SxV3 b) { return sx_v3(sx_sub(a.x, b.x), sx_sub(a.y, b.y), sx_sub(a.z, b.z)); }
SxV3 sx_v3_neg(SxV3 a) { return sx_v3(sx_neg(a.x), sx_neg(a.y), sx_neg(a.z)); }
SxV3 sx_v3_scale(Sx s, SxV3 a) { return sx_v3(sx_mul(s, a.x), sx_mul(s, a.y), sx_mul(s, a.z)); }
SxV3 sx_v3_scalec(double s, SxV3 a) { return sx_v3(sx_mulc(a.x, s), sx_mulc(a.y, s), sx_mulc(a.z, s)); }
Sx sx_v3_dot(SxV3 a, SxV3 b) {
  return sx_add(sx_add(sx_mul(a.x, b.x), sx_mul(a.y, b.y)), sx_mul(a.z, b.z));
}
SxV3 sx_v3_cross(SxV3 a, SxV3 b) {
  return sx_v3(sx_sub(sx_mul(a.y, b.z), sx_mul(a.z, b.y)), sx_sub(sx_mul(a.z, b.x), sx_mul(a.x, b.z)),
               sx_sub(sx_mul(a.x, b.y), sx_mul(a.y, b.x)));
}
Sx sx_v3_norm(SxV3 a) { return sx_sqrt(sx_v3_dot(a, a)); }

SxM33 sx_m33_identity(SxGraph *g) {
  static const double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  return sx_m33_num(g, id);
}
SxM33 sx_m33_num(SxGraph *g, const double m[9]) {
  SxM33 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r.m[i][j] = sx_num(g, m[3 * i + j]);
  return r;
}
SxM33 sx_m33_transpose(SxM33 a) {
  SxM33 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r.m[i][j] = a.m[j][i];
  return r;
}
SxM33 sx_m33_mul(SxM33 a, SxM33 b) {
  SxM33 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      r.m[i][j] = sx_add(sx_add(sx_mul(a.m[i][0], b.m[0][j]), sx_mul(a.m[i][1], b.m[1][j])),
                         sx_mul(a.m[i][2], b.m[2][j]));
  return r;
}
SxM33 sx_m33_add(SxM33 a, SxM33 b) {
  SxM33 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r.m[i][j] = sx_add(a.m[i][j], b.m[i][j]);
  return r;
}
SxV3 sx_m33_mulv(SxM33 a, SxV3 v) {
  return sx_v3(sx_v3_dot(sx_v3(a.m[0][0], a.m[0][1], a.m[0][2]), v),
               sx_v3_dot(sx_v3(a.m[1][0], a.m[1][1], a.m[1][2]), v),
               sx_v3_dot(sx_v3(a.m[2][0], a.m[2][1], a.m[2][2]), v));
}
SxV3 sx_m33_tmulv(SxM33 a, SxV3 v) { return sx_m33_mulv(sx_m33_transpose(a), v); }

static SxM33 rot_axis(int axis, Sx q) {
  SxGraph *g = q.g;
  Sx c = sx_cos(q), s = sx_sin(q), one = sx_num(g, 1), zero = sx_num(g, 0);
  SxM33 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r.m[i][j] = i == j ? (i == axis ? one : c) : zero;
  int i1 = (axis + 1) % 3, i2 = (axis + 2) % 3;
  r.m[i1][i2] = sx_neg(s);
  r.m[i2][i1] = s;
  return r;
}
SxM33 sx_m33_rotx(Sx q) { return rot_axis(0, q); }
SxM33 sx_m33_roty(Sx q) { return rot_axis(1, q); }
SxM33 sx_m33_rotz(Sx q) { return rot_axis(2, q); }

/* Rodrigues: R = c I + s [k]x + (1 - c) k k^T, for a unit axis k. */
SxM33 sx_m33_axis_angle(const double axis[3], Sx q) {
  double nrm = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double k[3] = {1, 0, 0};
  if (nrm > 0)
    for (int i = 0; i < 3; i++) k[i] = axis[i] / nrm;
  Sx c = sx_cos(q), s = sx_sin(q), omc = sx_csub(1.0, c);
  const double sk[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
  SxM33 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      Sx e = sx_add(sx_mulc(s, sk[i][j]), sx_mulc(omc, k[i] * k[j]));
      r.m[i][j] = i == j ? sx_add(c, e) : e;
    }
  return r;
}
SxM33 sx_m33_skew(SxV3 v) {
  Sx z = sx_c(v.x, 0);
  SxM33 r = {{{z, sx_neg(v.z), v.y}, {v.z, z, sx_neg(v.x)}, {sx_neg(v.y), v.x, z}}};
  return r;
}

SxSV sx_sv(SxV3 ang, SxV3 lin) {
  SxSV v = {ang, lin};
  return v;
}
SxSV sx_sv_zero(SxGraph *g) { return sx_sv(sx_v3_zero(g), sx_v3_zero(g)); }
SxSV sx_sv_add(SxSV a, SxSV b) { return sx_sv(sx_v3_add(a.ang, b.ang), sx_v3_add(a.lin, b.lin)); }
SxSV sx_sv_sub(SxSV a, SxSV b) { return sx_sv(sx_v3_sub(a.ang, b.ang), sx_v3_sub(a.lin, b.lin)); }
SxSV sx_sv_scale(Sx s, SxSV a) { return sx_sv(sx_v3_scale(s, a.ang), sx_v3_scale(s, a.lin)); }
Sx sx_sv_dot(SxSV a, SxSV b) { return sx_add(sx_v3_dot(a.ang, b.ang), sx_v3_dot(a.lin, b.lin)); }
SxSV sx_sv_crossm(SxSV v, SxSV m) {
  return sx_sv(sx_v3_cross(v.ang, m.ang), sx_v3_add(sx_v3_cross(v.ang, m.lin), sx_v3_cross(v.lin, m.ang)));
}
SxSV sx_sv_crossf(SxSV v, SxSV f) {
  return sx_sv(sx_v3_add(sx_v3_cross(v.ang, f.ang), sx_v3_cross(v.lin, f.lin)), sx_v3_cross(v.ang, f.lin));
}
SxXf sx_xf(SxM33 E, SxV3 r) {
  SxXf X = {E, r};
  return X;
}
SxSV sx_xf_motion(SxXf X, SxSV m) {
  return sx_sv(sx_m33_mulv(X.E, m.ang), sx_m33_mulv(X.E, sx_v3_sub(m.lin, sx_v3_cross(X.r, m.ang))));
}
SxSV sx_xf_force_t(SxXf X, SxSV f) {
  SxV3 ft = sx_m33_tmulv(X.E, f.lin);
  return sx_sv(sx_v3_add(sx_m33_tmulv(X.E, f.ang), sx_v3_cross(X.r, ft)), ft);
}
SxXf sx_xf_compose(SxXf X2, SxXf X1) {
  return sx_xf(sx_m33_mul(X2.E, X1.E), sx_v3_add(X1.r, sx_m33_tmulv(X1.E, X2.r)));
}
