/* sx_ad.c: algorithmic differentiation as graph transformations (forward and reverse sweeps that
 * emit nodes), and substitution. Derivative rules for every op live in partial(). */
#include <string.h>

#include "sx_ad.h"

/* d op(a, b) / d a (which = 0) or / d b (which = 1) as a node, for ops whose tangent is the
 * plain product partial * operand tangent. ORDER SX_OP (every differentiable op appears). */
static uint32_t partial(SxGraph *g, uint32_t v, int which) {
  uint32_t op = g->node[v].op, a = g->node[v].a, b = g->node[v].b;
  Sx A = sx_mk(g, a), B = sx_mk(g, b), V = sx_mk(g, v);
  Sx r;
  switch (op) {
  case SX_OP_MUL: r = which ? A : B; break;
  case SX_OP_DIV: r = which ? sx_neg(sx_div(V, B)) : sx_cdiv(1.0, B); break;
  case SX_OP_SQ: r = sx_mulc(A, 2.0); break;
  case SX_OP_SQRT: r = sx_cdiv(0.5, V); break;
  case SX_OP_POW:
    r = which ? sx_mul(sx_log(A), V) : sx_mul(B, sx_pow(A, sx_addc(B, -1.0)));
    break;
  case SX_OP_EXP: r = V; break;
  case SX_OP_LOG: r = sx_cdiv(1.0, A); break;
  case SX_OP_SIN: r = sx_cos(A); break;
  case SX_OP_COS: r = sx_neg(sx_sin(A)); break;
  case SX_OP_TAN: r = sx_addc(sx_sq(V), 1.0); break;
  case SX_OP_ASIN: r = sx_cdiv(1.0, sx_sqrt(sx_csub(1.0, sx_sq(A)))); break;
  case SX_OP_ACOS: r = sx_cdiv(-1.0, sx_sqrt(sx_csub(1.0, sx_sq(A)))); break;
  case SX_OP_ATAN: r = sx_cdiv(1.0, sx_addc(sx_sq(A), 1.0)); break;
  case SX_OP_ATAN2: { /* atan2(y, x): (x, -y) / (x^2 + y^2) */
    Sx den = sx_add(sx_sq(A), sx_sq(B));
    r = which ? sx_neg(sx_div(A, den)) : sx_div(B, den);
    break;
  }
  case SX_OP_SINH: r = sx_cosh(A); break;
  case SX_OP_COSH: r = sx_sinh(A); break;
  case SX_OP_TANH: r = sx_csub(1.0, sx_sq(V)); break;
  case SX_OP_ASINH: r = sx_cdiv(1.0, sx_sqrt(sx_addc(sx_sq(A), 1.0))); break;
  case SX_OP_ERF: r = sx_mulc(sx_exp(sx_neg(sx_sq(A))), 1.1283791670955126); break; /* 2/sqrt(pi) */
  case SX_OP_FABS: r = sx_sign(A); break;
  /* selections: 0/1 indicators, applied with IFZ (never multiplied) */
  case SX_OP_FMIN: r = which ? sx_lt(B, A) : sx_le(A, B); break;
  case SX_OP_FMAX: r = which ? sx_lt(A, B) : sx_le(B, A); break;
  default: r = sx_mk(g, SX_NONE); break; /* linear ops are handled by the sweeps */
  }
  return r.id;
}

SxAd *sx_ad_new(SxGraph *g, uint32_t nroots, const uint32_t *roots) {
  SxAd *ad = hl_calloc(1, sizeof *ad);
  if (!ad) return NULL;
  ad->g = g;
  ad->n = g->n;
  ad->norder = sx_topo(g, nroots, roots, &ad->order);
  ad->pa = hl_malloc(((size_t)ad->n + 1) * sizeof *ad->pa);
  ad->pb = hl_malloc(((size_t)ad->n + 1) * sizeof *ad->pb);
  ad->t = hl_malloc(((size_t)ad->n + 1) * sizeof *ad->t);
  if (ad->norder < 0 || !ad->pa || !ad->pb || !ad->t) return sx_ad_free(ad);
  memset(ad->pa, 0xff, ((size_t)ad->n + 1) * sizeof *ad->pa);
  memset(ad->pb, 0xff, ((size_t)ad->n + 1) * sizeof *ad->pb);
  return ad;
}

SxAd *sx_ad_free(SxAd *ad) {
  if (!ad) return NULL;
  hl_free(ad->order);
  hl_free(ad->pa);
  hl_free(ad->pb);
  hl_free(ad->t);
  hl_free(ad);
  return NULL;
}

static uint32_t cached_partial(SxAd *ad, uint32_t v, int which) {
  uint32_t *c = which ? ad->pb : ad->pa;
  if (c[v] == SX_NONE) c[v] = partial(ad->g, v, which);
  return c[v];
}

/* structural zero: SX_NONE or the constant 0 */
static uint32_t nz(const SxGraph *g, uint32_t id) {
  if (id == SX_NONE) return SX_NONE;
  const SxNode *nd = &g->node[id];
  if (nd->op == SX_OP_CONST && sx_node_const(nd) == 0.0) return SX_NONE;
  return id;
}

/* Tangent and adjoint arithmetic with SX_NONE as structural zero. Terms of the form
 * IFZ(c, u) (from an if_else branch) keep the IFZ outermost: p * IFZ(c, u) = IFZ(c, p * u) and
 * IFZ(c, u) + IFZ(c, v) = IFZ(c, u + v). Then a partial that is NaN or inf inside the branch not
 * taken (sqrt'(x) for x < 0, say) is masked instead of giving 0 * NaN = NaN in a gradient. */
static int is_ifz(const SxGraph *g, uint32_t id) { return id != SX_NONE && g->node[id].op == SX_OP_IFZ; }
static uint32_t ifz_t(SxGraph *g, uint32_t c, uint32_t t) {
  if (t == SX_NONE) return SX_NONE;
  return nz(g, sx_node(g, SX_OP_IFZ, c, t).id);
}
static uint32_t add_t(SxGraph *g, uint32_t x, uint32_t y) {
  if (x == SX_NONE) return y;
  if (y == SX_NONE) return x;
  if (is_ifz(g, x) && is_ifz(g, y) && g->node[x].a == g->node[y].a) {
    uint32_t c = g->node[x].a, u = g->node[x].b, v = g->node[y].b;
    return ifz_t(g, c, add_t(g, u, v));
  }
  return nz(g, sx_node(g, SX_OP_ADD, x, y).id);
}
static uint32_t neg_t(SxGraph *g, uint32_t x) {
  if (x == SX_NONE) return SX_NONE;
  if (is_ifz(g, x)) {
    uint32_t c = g->node[x].a, u = g->node[x].b;
    return ifz_t(g, c, neg_t(g, u));
  }
  return nz(g, sx_node(g, SX_OP_NEG, x, x).id);
}
static uint32_t sub_t(SxGraph *g, uint32_t x, uint32_t y) {
  if (y == SX_NONE) return x;
  if (x == SX_NONE) return neg_t(g, y);
  if (is_ifz(g, x) && is_ifz(g, y) && g->node[x].a == g->node[y].a) {
    uint32_t c = g->node[x].a, u = g->node[x].b, v = g->node[y].b;
    return ifz_t(g, c, sub_t(g, u, v));
  }
  return nz(g, sx_node(g, SX_OP_SUB, x, y).id);
}
static uint32_t mul_t(SxGraph *g, uint32_t p, uint32_t t) {
  if (p == SX_NONE || t == SX_NONE) return SX_NONE;
  if (is_ifz(g, t)) {
    uint32_t c = g->node[t].a, u = g->node[t].b;
    return ifz_t(g, c, mul_t(g, p, u));
  }
  return nz(g, sx_node(g, SX_OP_MUL, p, t).id);
}

int sx_ad_forward(SxAd *ad, uint32_t nseed, const uint32_t *seed_node, const uint32_t *seed_t) {
  SxGraph *g = ad->g;
  memset(ad->t, 0xff, ((size_t)ad->n + 1) * sizeof *ad->t);
  for (uint32_t k = 0; k < nseed; k++)
    if (seed_node[k] < ad->n) ad->t[seed_node[k]] = nz(g, seed_t[k]);
  for (long k = 0; k < ad->norder && !g->status; k++) {
    uint32_t v = ad->order[k];
    uint32_t op = g->node[v].op, a = g->node[v].a, b = g->node[v].b;
    if (op == SX_OP_CONST || op == SX_OP_SYM) continue;
    const SxOpInfo *oi = &sx_op_info[op];
    uint32_t ta = oi->d1a ? ad->t[a] : SX_NONE;
    uint32_t tb = oi->arity == 2 && oi->d1b ? ad->t[b] : SX_NONE;
    uint32_t r = SX_NONE;
    if (ta == SX_NONE && tb == SX_NONE) {
      ad->t[v] = SX_NONE;
      continue;
    }
    switch (op) {
    case SX_OP_ADD: r = add_t(g, ta, tb); break;
    case SX_OP_SUB: r = sub_t(g, ta, tb); break;
    case SX_OP_NEG: r = sub_t(g, SX_NONE, ta); break;
    case SX_OP_IFZ: r = ifz_t(g, a, tb); break;
    case SX_OP_FMIN:
    case SX_OP_FMAX:
      r = add_t(g, ta == SX_NONE ? SX_NONE : ifz_t(g, cached_partial(ad, v, 0), ta),
                tb == SX_NONE ? SX_NONE : ifz_t(g, cached_partial(ad, v, 1), tb));
      break;
    default:
      r = add_t(g, ta == SX_NONE ? SX_NONE : mul_t(g, cached_partial(ad, v, 0), ta),
                tb == SX_NONE ? SX_NONE : mul_t(g, cached_partial(ad, v, 1), tb));
      break;
    }
    ad->t[v] = r;
  }
  return g->status;
}

int sx_ad_reverse(SxAd *ad, uint32_t nseed, const uint32_t *seed_node, const uint32_t *seed_bar) {
  SxGraph *g = ad->g;
  uint32_t *bar = ad->t;
  memset(bar, 0xff, ((size_t)ad->n + 1) * sizeof *bar);
  for (uint32_t k = 0; k < nseed; k++)
    if (seed_node[k] < ad->n) bar[seed_node[k]] = add_t(g, bar[seed_node[k]], nz(g, seed_bar[k]));
  for (long k = ad->norder - 1; k >= 0 && !g->status; k--) {
    uint32_t v = ad->order[k];
    uint32_t vb = bar[v];
    if (vb == SX_NONE) continue;
    uint32_t op = g->node[v].op, a = g->node[v].a, b = g->node[v].b;
    if (op == SX_OP_CONST || op == SX_OP_SYM) continue;
    const SxOpInfo *oi = &sx_op_info[op];
    int hasb = oi->arity == 2 && oi->d1b;
    switch (op) {
    case SX_OP_ADD:
      bar[a] = add_t(g, bar[a], vb);
      bar[b] = add_t(g, bar[b], vb);
      break;
    case SX_OP_SUB:
      bar[a] = add_t(g, bar[a], vb);
      bar[b] = sub_t(g, bar[b], vb);
      break;
    case SX_OP_NEG: bar[a] = sub_t(g, bar[a], vb); break;
    case SX_OP_IFZ: bar[b] = add_t(g, bar[b], ifz_t(g, a, vb)); break;
    case SX_OP_FMIN:
    case SX_OP_FMAX:
      bar[a] = add_t(g, bar[a], ifz_t(g, cached_partial(ad, v, 0), vb));
      bar[b] = add_t(g, bar[b], ifz_t(g, cached_partial(ad, v, 1), vb));
      break;
    default:
      if (oi->d1a) bar[a] = add_t(g, bar[a], mul_t(g, cached_partial(ad, v, 0), vb));
      if (hasb) bar[b] = add_t(g, bar[b], mul_t(g, cached_partial(ad, v, 1), vb));
      break;
    }
  }
  return g->status;
}

/* ---- public graph-level transformations ------------------------------------------------------ */
static SxGraph *graph_of(uint32_t n, const Sx *x, SxGraph *g) {
  for (uint32_t k = 0; k < n; k++) {
    if (!sx_valid(x[k])) return NULL;
    if (!g) g = x[k].g;
    if (x[k].g != g) return NULL;
  }
  return g;
}

static void fill_none(uint32_t n, Sx *out, SxGraph *g) {
  for (uint32_t k = 0; k < n; k++) out[k] = sx_mk(g, SX_NONE);
}

int sx_forward(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, const Sx *dx, Sx *df) {
  SxGraph *g = graph_of(nf, f, NULL);
  g = g ? graph_of(nx, x, g) : NULL;
  g = g ? graph_of(nx, dx, g) : NULL;
  if (!g || g->status) {
    fill_none(nf, df, g);
    if (g) sx_graph_fail(g, HL_ERR_GRAPH, "sx_forward: invalid expression or mixed graphs");
    return g ? g->status : HL_ERR_GRAPH;
  }
  uint32_t *roots = hl_malloc(((size_t)nf + 2 * nx + 1) * sizeof *roots);
  SxAd *ad = NULL;
  if (!roots) goto oom;
  for (uint32_t k = 0; k < nf; k++) roots[k] = f[k].id;
  ad = sx_ad_new(g, nf, roots);
  if (!ad) goto oom;
  uint32_t *sn = roots, *sv = roots + nx;
  for (uint32_t k = 0; k < nx; k++) {
    sn[k] = x[k].id;
    sv[k] = dx[k].id;
  }
  sx_ad_forward(ad, nx, sn, sv);
  for (uint32_t k = 0; k < nf; k++) {
    uint32_t t = ad->t[f[k].id];
    df[k] = t == SX_NONE ? sx_num(g, 0.0) : sx_mk(g, t);
  }
  sx_ad_free(ad);
  hl_free(roots);
  return g->status;
oom:
  hl_free(roots);
  sx_graph_fail(g, HL_ERR_NOMEM, "sx_forward: out of memory");
  fill_none(nf, df, g);
  return HL_ERR_NOMEM;
}

int sx_reverse(uint32_t nf, const Sx *f, const Sx *fbar, uint32_t nx, const Sx *x, Sx *xbar) {
  SxGraph *g = graph_of(nf, f, NULL);
  g = g ? graph_of(nf, fbar, g) : NULL;
  g = g ? graph_of(nx, x, g) : NULL;
  if (!g || g->status) {
    fill_none(nx, xbar, g);
    if (g) sx_graph_fail(g, HL_ERR_GRAPH, "sx_reverse: invalid expression or mixed graphs");
    return g ? g->status : HL_ERR_GRAPH;
  }
  uint32_t *roots = hl_malloc(((size_t)2 * nf + 1) * sizeof *roots);
  SxAd *ad = NULL;
  if (!roots) goto oom;
  for (uint32_t k = 0; k < nf; k++) {
    roots[k] = f[k].id;
    roots[nf + k] = fbar[k].id;
  }
  ad = sx_ad_new(g, nf, roots);
  if (!ad) goto oom;
  sx_ad_reverse(ad, nf, roots, roots + nf);
  for (uint32_t k = 0; k < nx; k++) {
    uint32_t t = x[k].id < ad->n ? ad->t[x[k].id] : SX_NONE;
    xbar[k] = t == SX_NONE ? sx_num(g, 0.0) : sx_mk(g, t);
  }
  sx_ad_free(ad);
  hl_free(roots);
  return g->status;
oom:
  hl_free(roots);
  sx_graph_fail(g, HL_ERR_NOMEM, "sx_reverse: out of memory");
  fill_none(nx, xbar, g);
  return HL_ERR_NOMEM;
}

int sx_gradient(Sx f, uint32_t nx, const Sx *x, Sx *grad) {
  Sx one = sx_c(f, 1.0);
  return sx_reverse(1, &f, &one, nx, x, grad);
}

int sx_substitute(uint32_t n_ex, const Sx *ex, uint32_t n_v, const Sx *vars, const Sx *vals, Sx *out) {
  SxGraph *g = graph_of(n_ex, ex, NULL);
  g = g ? graph_of(n_v, vars, g) : NULL;
  g = g ? graph_of(n_v, vals, g) : NULL;
  if (!g || g->status) {
    fill_none(n_ex, out, g);
    if (g) sx_graph_fail(g, HL_ERR_GRAPH, "sx_substitute: invalid expression or mixed graphs");
    return g ? g->status : HL_ERR_GRAPH;
  }
  uint32_t n0 = g->n, *order = NULL;
  uint32_t *map = hl_malloc(((size_t)n0 + 1) * sizeof *map);
  uint32_t *roots = hl_malloc(((size_t)n_ex + 1) * sizeof *roots);
  long norder = -1;
  if (map && roots) {
    for (uint32_t k = 0; k < n_ex; k++) roots[k] = ex[k].id;
    norder = sx_topo(g, n_ex, roots, &order);
  }
  if (norder < 0) {
    hl_free(map);
    hl_free(roots);
    sx_graph_fail(g, HL_ERR_NOMEM, "sx_substitute: out of memory");
    fill_none(n_ex, out, g);
    return HL_ERR_NOMEM;
  }
  for (long k = 0; k < norder; k++) map[order[k]] = order[k];
  for (uint32_t k = 0; k < n_v; k++)
    if (g->node[vars[k].id].op != SX_OP_SYM) {
      sx_graph_fail(g, HL_ERR_INPUT, "sx_substitute: a variable to replace is not a symbol");
    } else {
      map[vars[k].id] = vals[k].id;
    }
  for (long k = 0; k < norder && !g->status; k++) {
    uint32_t v = order[k];
    uint32_t op = g->node[v].op, a = g->node[v].a, b = g->node[v].b;
    if (op == SX_OP_CONST || op == SX_OP_SYM) continue;
    if (map[a] == a && map[b] == b) continue;
    map[v] = sx_node(g, op, map[a], map[b]).id;
  }
  for (uint32_t k = 0; k < n_ex; k++) out[k] = g->status ? sx_mk(g, SX_NONE) : sx_mk(g, map[ex[k].id]);
  hl_free(map);
  hl_free(roots);
  hl_free(order);
  return g->status;
}
