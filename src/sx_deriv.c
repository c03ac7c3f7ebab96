/* sx_deriv.c: derivative functions — sparse Jacobian (coloured forward or reverse sweeps),
 * Lagrangian Hessian lower triangle (forward over reverse, star colouring), gradient. Each one
 * is built symbolically and compiled into a new SxFunc. */
#include <stdio.h>
#include <string.h>

#include "sx_ad.h"

/* Copy f's input descriptors for the derivative function (same symbols, same names). */
static SxVec *inputs_of(const SxFunc *f, Sx **xi, Arena *ar, int extra) {
  SxVec *v = arena_calloc(ar, (size_t)f->n_in + (size_t)extra + 1, sizeof *v);
  if (!v) return NULL;
  for (int i = 0; i < f->n_in; i++) {
    v[i].name = f->in_name[i];
    v[i].n = f->in_size[i];
    v[i].x = xi[i];
  }
  return v;
}

static int check_io(const SxFunc *f, int out, int in, SxErr *err, const char *what) {
  if (out < 0 || out >= f->n_out || in < 0 || in >= f->n_in) {
    sx_err_set(err, SX_ERR_ARG, "%s of '%s': expected an output index in 0..%d and an input index in 0..%d, got %d and %d",
               what, f->name, f->n_out - 1, f->n_in - 1, out, in);
    return -1;
  }
  return 0;
}

static SxFunc *finish(const char *fname, const char *oname, int nin, SxVec *vin, uint32_t nnz, Sx *nzv,
                      SxCsc *pat, SxErr *err) {
  SxFunc *d = sx_func_new(fname, nin, vin, 1, &(SxVec){oname, nnz, nzv}, err);
  if (!d) {
    sx_csc_free(pat);
    return NULL;
  }
  d->out_sp[0] = pat;
  return d;
}

SxFunc *sx_func_jacobian(const SxFunc *f, int out, int in, SxErr *err) {
  if (check_io(f, out, in, err, "Jacobian")) return NULL;
  SxCsc *pat = sx_tape_jac_sparsity(f, out, in, err), *pt = NULL;
  if (!pat) return NULL;
  Arena ar;
  arena_init(&ar);
  Sx **xi, **xo;
  SxFunc *d = NULL;
  SxAd *ad = NULL;
  SxGraph *g = sx_func_expand(f, &ar, &xi, &xo, err);
  if (!g) goto done;
  uint32_t m = f->out_size[out], n = f->in_size[in];
  uint32_t *colc = arena_alloc(&ar, ((size_t)n + 1) * sizeof *colc);
  uint32_t *colr = arena_alloc(&ar, ((size_t)m + 1) * sizeof *colr);
  uint32_t *roots = arena_alloc(&ar, ((size_t)m + n + 1) * sizeof *roots);
  uint32_t *sn = arena_alloc(&ar, ((size_t)m + n + 1) * sizeof *sn);
  uint32_t *sv = arena_alloc(&ar, ((size_t)m + n + 1) * sizeof *sv);
  Sx *nzv = arena_alloc(&ar, ((size_t)pat->nnz + 1) * sizeof *nzv);
  pt = sx_csc_transpose(pat);
  if (!colc || !colr || !roots || !sn || !sv || !nzv || !pt) goto oom;
  long nc = sx_colour_columns(pat, colc), nr = sx_colour_columns(pt, colr);
  if (nc < 0 || nr < 0) goto oom;
  for (uint32_t i = 0; i < m; i++) roots[i] = xo[out][i].id;
  ad = sx_ad_new(g, m, roots);
  if (!ad) goto oom;
  uint32_t one = sx_num(g, 1.0).id, zero = sx_num(g, 0.0).id;
  if (nc <= nr) { /* forward: one sweep per column colour */
    for (long c = 0; c < nc; c++) {
      uint32_t ns = 0;
      for (uint32_t j = 0; j < n; j++)
        if (colc[j] == (uint32_t)c) {
          sn[ns] = xi[in][j].id;
          sv[ns++] = one;
        }
      if (sx_ad_forward(ad, ns, sn, sv)) goto graph;
      for (uint32_t j = 0; j < n; j++) {
        if (colc[j] != (uint32_t)c) continue;
        for (uint32_t p = pat->colptr[j]; p < pat->colptr[j + 1]; p++) {
          uint32_t t = ad->t[roots[pat->row[p]]];
          nzv[p] = sx_mk(g, t == SX_NONE ? zero : t);
        }
      }
    }
  } else { /* reverse: one sweep per row colour */
    for (long c = 0; c < nr; c++) {
      uint32_t ns = 0;
      for (uint32_t i = 0; i < m; i++)
        if (colr[i] == (uint32_t)c) {
          sn[ns] = roots[i];
          sv[ns++] = one;
        }
      if (sx_ad_reverse(ad, ns, sn, sv)) goto graph;
      for (uint32_t j = 0; j < n; j++)
        for (uint32_t p = pat->colptr[j]; p < pat->colptr[j + 1]; p++) {
          if (colr[pat->row[p]] != (uint32_t)c) continue;
          uint32_t x = xi[in][j].id;
          uint32_t t = x < ad->n ? ad->t[x] : SX_NONE;
          nzv[p] = sx_mk(g, t == SX_NONE ? zero : t);
        }
    }
  }
  {
    SxVec *vin = inputs_of(f, xi, &ar, 0);
    if (!vin) goto oom;
    char nm[160];
    snprintf(nm, sizeof nm, "jac_%s", f->name);
    d = finish(nm, "jac", f->n_in, vin, pat->nnz, nzv, pat, err);
    pat = NULL;
  }
  goto done;
graph:
  sx_err_set(err, g->status, "Jacobian of '%s': %s", f->name, g->err);
  goto done;
oom:
  sx_err_set(err, SX_ERR_NOMEM, "Jacobian of '%s': out of memory", f->name);
done:
  sx_ad_free(ad);
  sx_graph_free(g);
  sx_csc_free(pat);
  sx_csc_free(pt);
  arena_free(&ar);
  return d;
}

/* Can every lower entry be read from one compressed column? (the star property, checked) */
static int recoverable(const SxCsc *h, const uint32_t *colour, long nc, uint32_t *cnt) {
  uint32_t n = h->ncol;
  memset(cnt, 0, (size_t)n * (size_t)nc * sizeof *cnt);
  for (uint32_t j = 0; j < n; j++)
    for (uint32_t p = h->colptr[j]; p < h->colptr[j + 1]; p++) cnt[(size_t)h->row[p] * nc + colour[j]]++;
  for (uint32_t j = 0; j < n; j++)
    for (uint32_t p = h->colptr[j]; p < h->colptr[j + 1]; p++) {
      uint32_t i = h->row[p];
      if (i < j) continue;
      if (cnt[(size_t)i * nc + colour[j]] != 1 && cnt[(size_t)j * nc + colour[i]] != 1) return 0;
    }
  return 1;
}

SxFunc *sx_func_hessian(const SxFunc *f, int out, int in, SxErr *err) {
  if (check_io(f, out, in, err, "Hessian")) return NULL;
  SxCsc *h = sx_tape_hess_sparsity(f, out, in, err), *low = NULL;
  if (!h) return NULL;
  Arena ar;
  arena_init(&ar);
  Sx **xi, **xo;
  SxFunc *d = NULL;
  SxAd *ad = NULL;
  SxGraph *g = sx_func_expand(f, &ar, &xi, &xo, err);
  if (!g) goto done;
  uint32_t m = f->out_size[out], n = f->in_size[in];
  Sx *lam = arena_alloc(&ar, ((size_t)m + 1) * sizeof *lam);
  Sx *gx = arena_alloc(&ar, ((size_t)n + 1) * sizeof *gx);
  uint32_t *colour = arena_alloc(&ar, ((size_t)n + 1) * sizeof *colour);
  uint32_t *roots = arena_alloc(&ar, ((size_t)n + 1) * sizeof *roots);
  uint32_t *sn = arena_alloc(&ar, ((size_t)n + 1) * sizeof *sn);
  uint32_t *sv = arena_alloc(&ar, ((size_t)n + 1) * sizeof *sv);
  if (!lam || !gx || !colour || !roots || !sn || !sv) goto oom;
  sx_sym_vec(g, "lam", m, lam);
  /* gradient of the Lagrangian by one reverse sweep seeded with the multipliers */
  {
    uint32_t *fr = arena_alloc(&ar, ((size_t)m + 1) * sizeof *fr);
    uint32_t *fl = arena_alloc(&ar, ((size_t)m + 1) * sizeof *fl);
    if (!fr || !fl) goto oom;
    for (uint32_t i = 0; i < m; i++) {
      fr[i] = xo[out][i].id;
      fl[i] = lam[i].id;
    }
    SxAd *rv = sx_ad_new(g, m, fr);
    if (!rv) goto oom;
    sx_ad_reverse(rv, m, fr, fl);
    for (uint32_t k = 0; k < n; k++) {
      uint32_t x = xi[in][k].id, t = x < rv->n ? rv->t[x] : SX_NONE;
      gx[k] = t == SX_NONE ? sx_num(g, 0.0) : sx_mk(g, t);
    }
    sx_ad_free(rv);
    if (g->status) goto graph;
  }
  long nc = sx_colour_star(h, colour);
  if (nc < 0) goto oom;
  uint32_t *cnt = hl_malloc(((size_t)n * (size_t)(nc > 0 ? nc : 1) + 1) * sizeof *cnt);
  if (!cnt) goto oom;
  if (!recoverable(h, colour, nc, cnt)) { /* cannot happen for a star colouring; stay exact */
    nc = sx_colour_columns(h, colour);
    hl_free(cnt);
    cnt = hl_malloc(((size_t)n * (size_t)(nc > 0 ? nc : 1) + 1) * sizeof *cnt);
    if (nc < 0 || !cnt || !recoverable(h, colour, nc, cnt)) {
      hl_free(cnt);
      goto oom;
    }
  }
  /* compressed Hessian: T[c][i] = d gx_i / d (sum of x_j of colour c), forward over reverse */
  uint32_t *T = arena_alloc(&ar, ((size_t)nc * n + 1) * sizeof *T);
  if (!T) {
    hl_free(cnt);
    goto oom;
  }
  for (uint32_t k = 0; k < n; k++) roots[k] = gx[k].id;
  ad = sx_ad_new(g, n, roots);
  if (!ad) {
    hl_free(cnt);
    goto oom;
  }
  uint32_t one = sx_num(g, 1.0).id, zero = sx_num(g, 0.0).id;
  for (long c = 0; c < nc; c++) {
    uint32_t ns = 0;
    for (uint32_t j = 0; j < n; j++)
      if (colour[j] == (uint32_t)c) {
        sn[ns] = xi[in][j].id;
        sv[ns++] = one;
      }
    if (sx_ad_forward(ad, ns, sn, sv)) {
      hl_free(cnt);
      goto graph;
    }
    for (uint32_t i = 0; i < n; i++) {
      uint32_t t = ad->t[roots[i]];
      T[(size_t)c * n + i] = t == SX_NONE ? zero : t;
    }
  }
  low = sx_func_hess_sparsity(f, out, in, err);
  Sx *nzv = low ? arena_alloc(&ar, ((size_t)low->nnz + 1) * sizeof *nzv) : NULL;
  if (!nzv) {
    hl_free(cnt);
    goto oom;
  }
  for (uint32_t j = 0; j < n; j++)
    for (uint32_t p = low->colptr[j]; p < low->colptr[j + 1]; p++) {
      uint32_t i = low->row[p];
      uint32_t id = cnt[(size_t)i * nc + colour[j]] == 1 ? T[(size_t)colour[j] * n + i]
                                                          : T[(size_t)colour[i] * n + j];
      nzv[p] = sx_mk(g, id);
    }
  hl_free(cnt);
  {
    SxVec *vin = inputs_of(f, xi, &ar, 1);
    if (!vin) goto oom;
    vin[f->n_in].name = "lam";
    vin[f->n_in].n = m;
    vin[f->n_in].x = lam;
    char nm[160];
    snprintf(nm, sizeof nm, "hess_%s", f->name);
    d = finish(nm, "hess", f->n_in + 1, vin, low->nnz, nzv, low, err);
    low = NULL;
  }
  goto done;
graph:
  sx_err_set(err, g->status, "Hessian of '%s': %s", f->name, g->err);
  goto done;
oom:
  sx_err_set(err, SX_ERR_NOMEM, "Hessian of '%s': out of memory", f->name);
done:
  sx_ad_free(ad);
  sx_graph_free(g);
  sx_csc_free(h);
  sx_csc_free(low);
  arena_free(&ar);
  return d;
}

SxFunc *sx_func_gradient(const SxFunc *f, int out, int in, SxErr *err) {
  if (check_io(f, out, in, err, "gradient")) return NULL;
  if (f->out_size[out] != 1) {
    sx_err_set(err, SX_ERR_ARG, "gradient of '%s': output '%s' has %u elements, expected a scalar", f->name,
               f->out_name[out], f->out_size[out]);
    return NULL;
  }
  Arena ar;
  arena_init(&ar);
  Sx **xi, **xo;
  SxFunc *d = NULL;
  SxGraph *g = sx_func_expand(f, &ar, &xi, &xo, err);
  if (!g) goto done;
  uint32_t n = f->in_size[in];
  Sx *gr = arena_alloc(&ar, ((size_t)n + 1) * sizeof *gr);
  SxVec *vin = inputs_of(f, xi, &ar, 0);
  if (!gr || !vin) {
    sx_err_set(err, SX_ERR_NOMEM, "gradient of '%s': out of memory", f->name);
    goto done;
  }
  sx_gradient(xo[out][0], n, xi[in], gr);
  char nm[160];
  snprintf(nm, sizeof nm, "grad_%s", f->name);
  d = sx_func_new(nm, f->n_in, vin, 1, &(SxVec){"grad", n, gr}, err);
done:
  sx_graph_free(g);
  arena_free(&ar);
  return d;
}
