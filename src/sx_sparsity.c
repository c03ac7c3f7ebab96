/* sx_sparsity.c: CSC patterns, Jacobian and Hessian sparsity by bitset sweeps over the tape
 * (64 directions a pass), and greedy column and star colourings. */
#include <stdlib.h>
#include <string.h>

#include "sx_impl.h"

/* ---- CSC helpers ----------------------------------------------------------------------------- */
SxCsc *sx_csc_new(uint32_t nrow, uint32_t ncol, uint32_t nnz) {
  SxCsc *s = hl_calloc(1, sizeof *s);
  if (!s) return NULL;
  s->nrow = nrow;
  s->ncol = ncol;
  s->nnz = nnz;
  s->colptr = hl_calloc((size_t)ncol + 1, sizeof *s->colptr);
  s->row = hl_malloc(((size_t)nnz + 1) * sizeof *s->row);
  if (!s->colptr || !s->row) return sx_csc_free(s);
  return s;
}

SxCsc *sx_csc_free(SxCsc *s) {
  if (!s) return NULL;
  hl_free(s->colptr);
  hl_free(s->row);
  hl_free(s);
  return NULL;
}

void sx_csc_triplets(const SxCsc *s, int base, int *irow, int *jcol) {
  for (uint32_t j = 0; j < s->ncol; j++)
    for (uint32_t p = s->colptr[j]; p < s->colptr[j + 1]; p++) {
      irow[p] = (int)s->row[p] + base;
      jcol[p] = (int)j + base;
    }
}

long sx_csc_find(const SxCsc *s, uint32_t i, uint32_t j) {
  if (j >= s->ncol) return -1;
  uint32_t lo = s->colptr[j], hi = s->colptr[j + 1];
  while (lo < hi) { /* rows sorted: binary search */
    uint32_t mid = lo + (hi - lo) / 2;
    if (s->row[mid] == i) return mid;
    if (s->row[mid] < i)
      lo = mid + 1;
    else
      hi = mid;
  }
  return -1;
}

SxCsc *sx_csc_transpose(const SxCsc *s) {
  SxCsc *t = sx_csc_new(s->ncol, s->nrow, s->nnz);
  if (!t) return NULL;
  for (uint32_t p = 0; p < s->nnz; p++) t->colptr[s->row[p] + 1]++;
  for (uint32_t i = 0; i < s->nrow; i++) t->colptr[i + 1] += t->colptr[i];
  uint32_t *next = hl_malloc(((size_t)s->nrow + 1) * sizeof *next);
  if (!next) return sx_csc_free(t);
  memcpy(next, t->colptr, (size_t)s->nrow * sizeof *next);
  for (uint32_t j = 0; j < s->ncol; j++) /* columns in order: rows of t come out sorted */
    for (uint32_t p = s->colptr[j]; p < s->colptr[j + 1]; p++) t->row[next[s->row[p]]++] = j;
  hl_free(next);
  return t;
}

/* Builds a CSC one block of 64 columns at a time from one bit word per row, so a pattern costs
 * O(nnz + nrow) memory, never nrow x ncol bits. Rows come out sorted within each column. */
typedef struct {
  SxCsc *s;      /* colptr filled as blocks arrive; row grown as needed */
  uint32_t cap;  /* capacity of s->row */
} Collector;

static int collect_block(Collector *c, uint32_t base, const uint64_t *rowbits) {
  SxCsc *s = c->s;
  uint32_t cnt[65] = {0}, nb = s->ncol - base < 64 ? s->ncol - base : 64;
  for (uint32_t i = 0; i < s->nrow; i++)
    for (uint64_t m = rowbits[i]; m; m &= m - 1) cnt[__builtin_ctzll(m) + 1]++;
  for (uint32_t k = 0; k < 64; k++) cnt[k + 1] += cnt[k];
  uint32_t add = cnt[64];
  if ((uint64_t)s->nnz + add > UINT32_MAX) return -1;
  if (s->nnz + add > c->cap) {
    uint32_t cap = c->cap;
    while (cap < s->nnz + add) cap = cap > UINT32_MAX / 2 ? UINT32_MAX : 2 * cap;
    uint32_t *r = hl_realloc(s->row, (size_t)cap * sizeof *r);
    if (!r) return HL_ERR_NOMEM;
    s->row = r;
    c->cap = cap;
  }
  uint32_t *dst = s->row + s->nnz;
  for (uint32_t k = 0; k < nb; k++) s->colptr[base + k + 1] = s->nnz + cnt[k + 1];
  for (uint32_t i = 0; i < s->nrow; i++) /* rows in order: sorted within each column */
    for (uint64_t m = rowbits[i]; m; m &= m - 1) dst[cnt[__builtin_ctzll(m)]++] = i;
  s->nnz += add;
  return 0;
}

static int collector_init(Collector *c, uint32_t nrow, uint32_t ncol) {
  c->s = sx_csc_new(nrow, ncol, 0);
  c->cap = 1;
  return c->s ? 0 : -1;
}

/* ---- Jacobian pattern: forward sweep of dependency bits ----------------------------------- */
SxCsc *sx_tape_jac_sparsity(const SxFunc *f, int out, int in, HlError *err) {
  if (out < 0 || out >= f->n_out || in < 0 || in >= f->n_in) {
    hl_error(err, HL_ERR_INPUT, "%s: no output %d or input %d", f->name, out, in);
    return NULL;
  }
  uint32_t m = f->out_size[out], n = f->in_size[in];
  size_t words = ((size_t)n + 63) / 64;
  uint64_t *bits = hl_calloc((size_t)m + 1, sizeof *bits); /* one word per row, per block */
  uint64_t *w = hl_calloc((size_t)f->nw + 1, sizeof *w);
  SxCsc *s = NULL;
  Collector col = {NULL, 0};
  if (!bits || !w || collector_init(&col, m, n)) goto done;
  for (size_t blk = 0; blk < words; blk++) {
    uint32_t base = (uint32_t)(blk * 64);
    memset(bits, 0, ((size_t)m + 1) * sizeof *bits);
    for (uint32_t k = 0; k < f->ntape; k++) {
      const SxInstr *I = &f->tape[k];
      switch (I->op) {
      case SX_OP_CONST: w[I->res] = 0; break;
      case SX_OP_INPUT:
        w[I->res] = (int)I->u.i.a == in && I->u.i.b >= base && I->u.i.b - base < 64
                        ? 1ULL << (I->u.i.b - base)
                        : 0;
        break;
      case SX_OP_OUTPUT:
        if ((int)I->res == out) bits[I->u.i.b] |= w[I->u.i.a];
        break;
      case SX_OP_MULADD:
      case SX_OP_MULSUB:
      case SX_OP_SUBMUL:
        w[I->res] = w[I->u.i.a] | w[I->u.i.b] | w[I->c];
        break;
      default: {
        const SxOpInfo *oi = &sx_op_info[I->op];
        w[I->res] = (oi->d1a ? w[I->u.i.a] : 0) | (oi->d1b ? w[I->u.i.b] : 0);
      }
      }
    }
    if (collect_block(&col, base, bits)) goto done;
  }
  s = col.s;
  col.s = NULL;
done:
  sx_csc_free(col.s);
  if (!s) hl_error(err, HL_ERR_NOMEM, "%s: out of memory computing a Jacobian pattern", f->name);
  hl_free(bits);
  hl_free(w);
  return s;
}

/* ---- Hessian pattern: forward dependency bits, then a reverse sweep of second-order bits --- */
SxCsc *sx_tape_hess_sparsity(const SxFunc *f, int out, int in, HlError *err) {
  if (out < 0 || out >= f->n_out || in < 0 || in >= f->n_in) {
    hl_error(err, HL_ERR_INPUT, "%s: no output %d or input %d", f->name, out, in);
    return NULL;
  }
  uint32_t n = f->in_size[in], nt = f->ntape;
  size_t words = ((size_t)n + 63) / 64;
  uint64_t *bits = hl_calloc((size_t)n + 1, sizeof *bits); /* one word per row, per block */
  uint64_t *w = hl_calloc((size_t)f->nw + 1, sizeof *w);
  Collector col = {NULL, 0};
  uint64_t *da = hl_malloc(((size_t)nt + 1) * sizeof *da), *db = hl_malloc(((size_t)nt + 1) * sizeof *db);
  uint8_t *live = hl_calloc((size_t)nt + 1, 1); /* result of instruction k has a nonzero adjoint */
  uint8_t *lw = hl_calloc((size_t)f->nw + 1, 1);
  SxCsc *s = NULL;
  if (!bits || !w || !da || !db || !live || !lw || collector_init(&col, n, n)) goto done;
  /* which values carry an adjoint to the chosen output (independent of the input block) */
  for (uint32_t k = nt; k-- > 0;) {
    const SxInstr *I = &f->tape[k];
    if (I->op == SX_OP_OUTPUT) {
      if ((int)I->res == out) lw[I->u.i.a] = 1;
      continue;
    }
    live[k] = lw[I->res];
    lw[I->res] = 0;
    if (!live[k] || I->op == SX_OP_CONST || I->op == SX_OP_INPUT) continue;
    if (sx_op_fused(I->op)) {
      lw[I->u.i.a] = lw[I->u.i.b] = lw[I->c] = 1;
      continue;
    }
    const SxOpInfo *oi = &sx_op_info[I->op];
    if (oi->d1a) lw[I->u.i.a] = 1;
    if (oi->d1b) lw[I->u.i.b] = 1;
  }
  for (size_t blk = 0; blk < words; blk++) {
    uint32_t base = (uint32_t)(blk * 64);
    memset(bits, 0, ((size_t)n + 1) * sizeof *bits);
    for (uint32_t k = 0; k < nt; k++) {
      const SxInstr *I = &f->tape[k];
      switch (I->op) {
      case SX_OP_CONST: w[I->res] = 0; break;
      case SX_OP_INPUT:
        w[I->res] = (int)I->u.i.a == in && I->u.i.b >= base && I->u.i.b - base < 64
                        ? 1ULL << (I->u.i.b - base)
                        : 0;
        break;
      case SX_OP_OUTPUT: break;
      case SX_OP_MULADD:
      case SX_OP_MULSUB:
      case SX_OP_SUBMUL:
        da[k] = w[I->u.i.a];
        db[k] = w[I->u.i.b];
        w[I->res] = da[k] | db[k] | w[I->c];
        break;
      default: {
        const SxOpInfo *oi = &sx_op_info[I->op];
        da[k] = w[I->u.i.a];
        db[k] = w[I->u.i.b];
        w[I->res] = (oi->d1a ? da[k] : 0) | (oi->d1b ? db[k] : 0);
      }
      }
    }
    memset(w, 0, ((size_t)f->nw + 1) * sizeof *w); /* now second-order bits per slot */
    for (uint32_t k = nt; k-- > 0;) {
      const SxInstr *I = &f->tape[k];
      if (I->op == SX_OP_OUTPUT) continue;
      uint64_t h = w[I->res];
      w[I->res] = 0;
      if (!live[k]) continue;
      if (I->op == SX_OP_INPUT) {
        if ((int)I->u.i.a == in) bits[I->u.i.b] |= h;
        continue;
      }
      if (I->op == SX_OP_CONST) continue;
      if (sx_op_fused(I->op)) { /* a*b (+/-) c: the product's cross term, c linear */
        w[I->u.i.a] |= h | db[k];
        w[I->u.i.b] |= h | da[k];
        w[I->c] |= h;
        continue;
      }
      const SxOpInfo *oi = &sx_op_info[I->op];
      uint64_t ha = 0, hb = 0;
      if (oi->d1a) ha |= h;
      if (oi->d1b) hb |= h;
      if (oi->d2aa) ha |= da[k];
      if (oi->d2ab) {
        ha |= db[k];
        hb |= da[k];
      }
      if (oi->d2bb) hb |= db[k];
      w[I->u.i.a] |= ha;
      if (oi->arity == 2) w[I->u.i.b] |= hb;
    }
    if (collect_block(&col, base, bits)) goto done;
  }
  /* symmetric by construction: an interaction of operands a and b at a node adds
   * dep(a) x dep(b) and dep(b) x dep(a) (the random-DAG tests check it against dense Hessians) */
  s = col.s;
  col.s = NULL;
done:
  sx_csc_free(col.s);
  if (!s) hl_error(err, HL_ERR_NOMEM, "%s: out of memory computing a Hessian pattern", f->name);
  hl_free(bits);
  hl_free(w);
  hl_free(da);
  hl_free(db);
  hl_free(live);
  hl_free(lw);
  return s;
}

static SxCsc *lower_of(const SxCsc *s) {
  uint32_t nnz = 0;
  for (uint32_t j = 0; j < s->ncol; j++)
    for (uint32_t p = s->colptr[j]; p < s->colptr[j + 1]; p++) nnz += s->row[p] >= j;
  SxCsc *l = sx_csc_new(s->nrow, s->ncol, nnz);
  if (!l) return NULL;
  uint32_t q = 0;
  for (uint32_t j = 0; j < s->ncol; j++) {
    for (uint32_t p = s->colptr[j]; p < s->colptr[j + 1]; p++)
      if (s->row[p] >= j) l->row[q++] = s->row[p];
    l->colptr[j + 1] = q;
  }
  return l;
}

SxCsc *sx_func_jac_sparsity(const SxFunc *f, int out, int in, HlError *err) {
  return sx_tape_jac_sparsity(f, out, in, err);
}

SxCsc *sx_func_hess_sparsity(const SxFunc *f, int out, int in, HlError *err) {
  SxCsc *h = sx_tape_hess_sparsity(f, out, in, err);
  if (!h) return NULL;
  SxCsc *l = lower_of(h);
  sx_csc_free(h);
  if (!l) hl_error(err, HL_ERR_NOMEM, "out of memory");
  return l;
}

/* Graph-level patterns: a temporary function over x plus every other symbol the outputs use. */
static SxFunc *temp_func(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, HlError *err) {
  SxGraph *g = NULL;
  for (uint32_t k = 0; k < nf && !g; k++) g = f[k].g;
  for (uint32_t k = 0; k < nx && !g; k++) g = x[k].g;
  if (!g) return sx_func_new("pattern", 1, &(SxVec){"x", nx, x}, 1, &(SxVec){"f", nf, f}, err);
  uint32_t *roots = hl_malloc(((size_t)nf + 1) * sizeof *roots), *order = NULL;
  uint8_t *isx = hl_calloc((size_t)g->n + 1, 1);
  Sx *par = NULL;
  long no = -1;
  SxFunc *fn = NULL;
  if (roots && isx) {
    for (uint32_t k = 0; k < nf; k++) roots[k] = sx_valid(f[k]) && f[k].g == g ? f[k].id : 0;
    no = sx_topo(g, nf, roots, &order);
  }
  if (no >= 0) par = hl_malloc(((size_t)no + 1) * sizeof *par);
  if (!par) {
    hl_error(err, HL_ERR_NOMEM, "out of memory computing a pattern");
    goto done;
  }
  for (uint32_t k = 0; k < nx; k++)
    if (sx_valid(x[k]) && x[k].g == g) isx[x[k].id] = 1;
  uint32_t np = 0;
  for (long k = 0; k < no; k++)
    if (g->node[order[k]].op == SX_OP_SYM && !isx[order[k]]) par[np++] = sx_mk(g, order[k]);
  SxVec in[2] = {{"x", nx, x}, {"p", np, par}};
  fn = sx_func_new("pattern", 2, in, 1, &(SxVec){"f", nf, f}, err);
done:
  hl_free(roots);
  hl_free(order);
  hl_free(isx);
  hl_free(par);
  return fn;
}

SxCsc *sx_jac_sparsity(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, HlError *err) {
  SxFunc *fn = temp_func(nf, f, nx, x, err);
  if (!fn) return NULL;
  SxCsc *s = sx_tape_jac_sparsity(fn, 0, 0, err);
  sx_func_free(fn);
  return s;
}

SxCsc *sx_hess_sparsity(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, HlError *err) {
  SxFunc *fn = temp_func(nf, f, nx, x, err);
  if (!fn) return NULL;
  SxCsc *s = sx_tape_hess_sparsity(fn, 0, 0, err);
  sx_func_free(fn);
  return s;
}

/* ---- colourings -------------------------------------------------------------------------------- */
/* Columns that share a row get different colours (distance-2 in the column intersection graph).
 * Greedy in natural order, forbidden colours marked with a stamp (no clearing). */
long sx_colour_columns(const SxCsc *s, uint32_t *colour) {
  SxCsc *t = sx_csc_transpose(s); /* rows -> columns */
  uint32_t *mark = hl_malloc(((size_t)s->ncol + 1) * sizeof *mark);
  if (!t || !mark) {
    sx_csc_free(t);
    hl_free(mark);
    return HL_ERR_NOMEM;
  }
  memset(mark, 0xff, ((size_t)s->ncol + 1) * sizeof *mark);
  uint32_t ncol = 0;
  for (uint32_t j = 0; j < s->ncol; j++) {
    for (uint32_t p = s->colptr[j]; p < s->colptr[j + 1]; p++) {
      uint32_t i = s->row[p];
      for (uint32_t q = t->colptr[i]; q < t->colptr[i + 1]; q++) {
        uint32_t k = t->row[q];
        if (k < j) mark[colour[k]] = j;
      }
    }
    uint32_t c = 0;
    while (mark[c] == j) c++;
    colour[j] = c;
    if (c + 1 > ncol) ncol = c + 1;
  }
  sx_csc_free(t);
  hl_free(mark);
  return ncol;
}

/* Star colouring of a symmetric pattern (diagonal ignored): adjacent vertices differ and no path
 * on four vertices is two-coloured, so every entry can be read directly from one compressed
 * column (Gebremedhin, Manne and Pothen, SIAM Review 47, 2005). When colouring v we forbid, for
 * every all-coloured P4 through v: the colours of v's neighbours; colour(x) for v-w-x-y with
 * colour(y) = colour(w); colour(y) for w-v-x-y with colour(w) = colour(x). */
long sx_colour_star(const SxCsc *s, uint32_t *colour) {
  uint32_t n = s->ncol;
  uint32_t *mark = hl_malloc(((size_t)n + 2) * sizeof *mark);
  uint32_t *cnt = hl_calloc((size_t)n + 2, sizeof *cnt);
  uint32_t *cstamp = hl_malloc(((size_t)n + 2) * sizeof *cstamp);
  if (!mark || !cnt || !cstamp) {
    hl_free(mark);
    hl_free(cnt);
    hl_free(cstamp);
    return HL_ERR_NOMEM;
  }
  memset(mark, 0xff, ((size_t)n + 2) * sizeof *mark);
  memset(cstamp, 0xff, ((size_t)n + 2) * sizeof *cstamp);
  const uint32_t NONE = SX_NONE;
  for (uint32_t j = 0; j < n; j++) colour[j] = NONE;
  uint32_t ncolours = 0;
#define NB_BEGIN(v, p) for (uint32_t p = s->colptr[v]; p < s->colptr[(v) + 1]; p++)
  for (uint32_t v = 0; v < n; v++) {
    /* colour counts among v's coloured neighbours */
    NB_BEGIN(v, p) {
      uint32_t w = s->row[p];
      if (w == v || colour[w] == NONE) continue;
      uint32_t c = colour[w];
      if (cstamp[c] != v) {
        cstamp[c] = v;
        cnt[c] = 0;
      }
      cnt[c]++;
      mark[c] = v;
    }
    NB_BEGIN(v, p) {
      uint32_t w = s->row[p];
      if (w == v || colour[w] == NONE) continue;
      uint32_t cw = colour[w];
      int twice = cnt[cw] >= 2;
      NB_BEGIN(w, q) {
        uint32_t x = s->row[q];
        if (x == v || x == w || colour[x] == NONE) continue;
        if (twice) mark[colour[x]] = v; /* x-w-v-w' */
        if (mark[colour[x]] == v) continue;
        NB_BEGIN(x, r) {
          uint32_t y = s->row[r];
          if (y == w || y == x || colour[y] == NONE) continue;
          if (colour[y] == cw) {
            mark[colour[x]] = v;
            break;
          }
        }
      }
    }
    uint32_t c = 0;
    while (mark[c] == v) c++;
    colour[v] = c;
    if (c + 1 > ncolours) ncolours = c + 1;
  }
#undef NB_BEGIN
  hl_free(mark);
  hl_free(cnt);
  hl_free(cstamp);
  return ncolours;
}
