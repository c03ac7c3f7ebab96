/* sx_deriv.c: derivative functions — sparse Jacobian (coloured forward or reverse sweeps),
 * Lagrangian Hessian lower triangle (star colouring; forward or reverse over the reverse
 * gradient), gradient. Each one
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

static int check_io(const SxFunc *f, int out, int in, HlError *err, const char *what) {
  if (out < 0 || out >= f->n_out || in < 0 || in >= f->n_in) {
    return hl_error(err, HL_ERR_INPUT,
                    "%s of '%s': expected an output index in 0..%d and an input index in 0..%d, "
                    "got %d and %d", what, f->name, f->n_out - 1, f->n_in - 1, out, in);
  }
  return 0;
}

static SxFunc *finish(const char *fname, const char *oname, int nin, SxVec *vin, uint32_t nnz, Sx *nzv,
                      SxCsc *pat, HlError *err) {
  SxFunc *d = sx_func_new(fname, nin, vin, 1, &(SxVec){oname, nnz, nzv}, err);
  if (!d) {
    sx_csc_free(pat);
    return NULL;
  }
  d->out_sp[0] = pat;
  return d;
}

/* One attempt at a derivative, in its own expansion of f, so that forward and reverse sweeps can
 * be compared by the number of nodes they create (a good proxy for the tape length). */
typedef struct {
  Arena ar;
  SxGraph *g;
  Sx **xi, **xo;
  Sx *lam;     /* Hessian: multipliers */
  uint32_t *y; /* roots of the sweeps (outputs, or the gradient for the Hessian) */
  uint32_t *T; /* compressed derivatives */
  long growth; /* nodes created by the sweeps */
} Attempt;

static void attempt_free(Attempt *a) {
  sx_graph_free(a->g);
  arena_free(&a->ar);
  memset(a, 0, sizeof *a);
}

/* Compressed sweeps over y (m) w.r.t. symbols x (n). Forward, one per column colour:
 * T[c*m + i] = sum over j of colour c of dy_i/dx_j. Reverse, one per row colour:
 * T[c*n + j] = sum over i of colour c of dy_i/dx_j. */
static int sweeps(SxGraph *g, uint32_t m, const uint32_t *y, uint32_t n, const uint32_t *x, int fwd,
                  const uint32_t *colour, long nc, uint32_t *T) {
  size_t cap = (size_t)(m > n ? m : n) + 1;
  uint32_t *sn = hl_malloc(cap * sizeof *sn), *sv = hl_malloc(cap * sizeof *sv);
  SxAd *ad = sn && sv ? sx_ad_new(g, m, y) : NULL;
  int rc = HL_ERR_NOMEM;
  if (!ad) goto done;
  uint32_t one = sx_num(g, 1.0).id, zero = sx_num(g, 0.0).id;
  for (long c = 0; c < nc && !g->status; c++) {
    uint32_t ns = 0;
    if (fwd) {
      for (uint32_t j = 0; j < n; j++)
        if (colour[j] == (uint32_t)c) {
          sn[ns] = x[j];
          sv[ns++] = one;
        }
      sx_ad_forward(ad, ns, sn, sv);
      for (uint32_t i = 0; i < m; i++) {
        uint32_t t = ad->t[y[i]];
        T[(size_t)c * m + i] = t == SX_NONE ? zero : t;
      }
    } else {
      for (uint32_t i = 0; i < m; i++)
        if (colour[i] == (uint32_t)c) {
          sn[ns] = y[i];
          sv[ns++] = one;
        }
      sx_ad_reverse(ad, ns, sn, sv);
      for (uint32_t j = 0; j < n; j++) {
        uint32_t t = x[j] < ad->n ? ad->t[x[j]] : SX_NONE;
        T[(size_t)c * n + j] = t == SX_NONE ? zero : t;
      }
    }
  }
  rc = g->status;
done:
  sx_ad_free(ad);
  hl_free(sn);
  hl_free(sv);
  return rc;
}

/* Expand f for an attempt; for the Hessian (lagr) also the multipliers and the gradient of the
 * Lagrangian by one reverse sweep, which become the roots y. */
static int attempt_init(Attempt *a, const SxFunc *f, int out, int in, int lagr, HlError *err) {
  memset(a, 0, sizeof *a);
  arena_init(&a->ar);
  a->g = sx_func_expand(f, &a->ar, &a->xi, &a->xo, err);
  if (!a->g) return HL_ERR_NOMEM;
  uint32_t m = f->out_size[out], n = f->in_size[in];
  a->y = arena_alloc(&a->ar, ((size_t)(lagr ? n : m) + 1) * sizeof *a->y);
  if (!a->y) return HL_ERR_NOMEM;
  if (!lagr) {
    for (uint32_t i = 0; i < m; i++) a->y[i] = a->xo[out][i].id;
    return HL_OK;
  }
  a->lam = arena_alloc(&a->ar, ((size_t)m + 1) * sizeof *a->lam);
  uint32_t *fr = arena_alloc(&a->ar, ((size_t)m + 1) * sizeof *fr);
  uint32_t *fl = arena_alloc(&a->ar, ((size_t)m + 1) * sizeof *fl);
  if (!a->lam || !fr || !fl) return HL_ERR_NOMEM;
  sx_sym_vec(a->g, "lam", m, a->lam);
  for (uint32_t i = 0; i < m; i++) {
    fr[i] = a->xo[out][i].id;
    fl[i] = a->lam[i].id;
  }
  SxAd *rv = sx_ad_new(a->g, m, fr);
  if (!rv) return HL_ERR_NOMEM;
  sx_ad_reverse(rv, m, fr, fl);
  for (uint32_t k = 0; k < n; k++) {
    uint32_t x = a->xi[in][k].id, t = x < rv->n ? rv->t[x] : SX_NONE;
    a->y[k] = t == SX_NONE ? sx_num(a->g, 0.0).id : t;
  }
  sx_ad_free(rv);
  return a->g->status;
}

static int attempt_run(Attempt *a, const SxFunc *f, int out, int in, int lagr, int fwd, const uint32_t *colour,
                       long nc, HlError *err) {
  int rc = attempt_init(a, f, out, in, lagr, err);
  if (rc) return rc;
  uint32_t m = lagr ? f->in_size[in] : f->out_size[out], n = f->in_size[in];
  a->T = arena_alloc(&a->ar, ((size_t)nc * (fwd ? m : n) + 1) * sizeof *a->T);
  uint32_t *x = arena_alloc(&a->ar, ((size_t)n + 1) * sizeof *x);
  if (!a->T || !x) return HL_ERR_NOMEM;
  for (uint32_t j = 0; j < n; j++) x[j] = a->xi[in][j].id;
  uint32_t n0 = a->g->n;
  rc = sweeps(a->g, m, a->y, n, x, fwd, colour, nc, a->T);
  a->growth = (long)a->g->n - n0;
  return rc;
}

static void attempt_error(const Attempt *a, int rc, const SxFunc *f, const char *what, HlError *err) {
  if (a->g && a->g->status)
    hl_error(err, a->g->status, "%s of '%s': %s", what, f->name, a->g->err);
  else if (rc == HL_ERR_NOMEM)
    hl_error(err, HL_ERR_NOMEM, "%s of '%s': out of memory", what, f->name);
}

SxFunc *sx_func_jacobian(const SxFunc *f, int out, int in, HlError *err) {
  if (check_io(f, out, in, err, "Jacobian")) return NULL;
  SxCsc *pat = sx_tape_jac_sparsity(f, out, in, err), *pt = NULL;
  if (!pat) return NULL;
  uint32_t m = f->out_size[out], n = f->in_size[in];
  uint32_t *colc = hl_malloc(((size_t)n + 1) * sizeof *colc), *colr = hl_malloc(((size_t)m + 1) * sizeof *colr);
  Attempt A[2];
  memset(A, 0, sizeof A);
  SxFunc *d = NULL;
  int best = -1, rc = HL_OK;
  pt = sx_csc_transpose(pat);
  long nc = -1, nr = -1;
  if (colc && colr && pt) {
    nc = sx_colour_columns(pat, colc);
    nr = sx_colour_columns(pt, colr);
  }
  if (nc < 0 || nr < 0) {
    hl_error(err, HL_ERR_NOMEM, "Jacobian of '%s': out of memory", f->name);
    goto done;
  }
  /* forward sweeps (one per column colour) and reverse sweeps (one per row colour) are both
   * tried unless one needs far more colours; the smaller graph wins */
  for (int mode = 0; mode < 2; mode++) {
    int fwd = mode == 0;
    if (fwd ? nc > 3 * nr + 2 : nr > 3 * nc + 2) continue;
    rc = attempt_run(&A[mode], f, out, in, 0, fwd, fwd ? colc : colr, fwd ? nc : nr, err);
    if (rc) {
      attempt_error(&A[mode], rc, f, "Jacobian", err);
      goto done;
    }
    if (best < 0 || A[mode].growth < A[best].growth) best = mode;
  }
  {
    Attempt *a = &A[best];
    Sx *nzv = arena_alloc(&a->ar, ((size_t)pat->nnz + 1) * sizeof *nzv);
    SxVec *vin = inputs_of(f, a->xi, &a->ar, 0);
    if (!nzv || !vin) {
      hl_error(err, HL_ERR_NOMEM, "Jacobian of '%s': out of memory", f->name);
      goto done;
    }
    for (uint32_t j = 0; j < n; j++)
      for (uint32_t p = pat->colptr[j]; p < pat->colptr[j + 1]; p++) {
        uint32_t i = pat->row[p];
        nzv[p] = sx_mk(a->g, best == 0 ? a->T[(size_t)colc[j] * m + i] : a->T[(size_t)colr[i] * n + j]);
      }
    char nm[160];
    snprintf(nm, sizeof nm, "jac_%s", f->name);
    d = finish(nm, "jac", f->n_in, vin, pat->nnz, nzv, pat, err);
    pat = NULL;
  }
done:
  attempt_free(&A[0]);
  attempt_free(&A[1]);
  sx_csc_free(pat);
  sx_csc_free(pt);
  hl_free(colc);
  hl_free(colr);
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

SxFunc *sx_func_hessian(const SxFunc *f, int out, int in, HlError *err) {
  if (check_io(f, out, in, err, "Hessian")) return NULL;
  SxCsc *h = sx_tape_hess_sparsity(f, out, in, err), *low = NULL;
  if (!h) return NULL;
  uint32_t m = f->out_size[out], n = f->in_size[in];
  uint32_t *colour = hl_malloc(((size_t)n + 1) * sizeof *colour), *cnt = NULL;
  Attempt A[2];
  memset(A, 0, sizeof A);
  SxFunc *d = NULL;
  int best = -1, rc;
  long nc = colour ? sx_colour_star(h, colour) : -1;
  if (nc >= 0) cnt = hl_malloc(((size_t)n * (size_t)(nc > 0 ? nc : 1) + 1) * sizeof *cnt);
  if (cnt && !recoverable(h, colour, nc, cnt)) { /* cannot happen for a star colouring; stay exact */
    nc = sx_colour_columns(h, colour);
    hl_free(cnt);
    cnt = nc >= 0 ? hl_malloc(((size_t)n * (size_t)(nc > 0 ? nc : 1) + 1) * sizeof *cnt) : NULL;
    if (cnt && !recoverable(h, colour, nc, cnt)) {
      hl_free(cnt);
      cnt = NULL;
    }
  }
  low = cnt ? sx_func_hess_sparsity(f, out, in, err) : NULL;
  if (!low) {
    hl_error(err, HL_ERR_NOMEM, "Hessian of '%s': out of memory", f->name);
    goto done;
  }
  /* forward over reverse, and reverse over reverse (the Hessian is symmetric, so both give the
   * same compressed H S); the smaller graph wins */
  for (int mode = 0; mode < 2; mode++) {
    rc = attempt_run(&A[mode], f, out, in, 1, mode == 0, colour, nc, err);
    if (rc) {
      attempt_error(&A[mode], rc, f, "Hessian", err);
      goto done;
    }
    if (best < 0 || A[mode].growth < A[best].growth) best = mode;
  }
  {
    Attempt *a = &A[best];
    const uint32_t *T = a->T;
    Sx *nzv = arena_alloc(&a->ar, ((size_t)low->nnz + 1) * sizeof *nzv);
    SxVec *vin = inputs_of(f, a->xi, &a->ar, 1);
    if (!nzv || !vin) {
      hl_error(err, HL_ERR_NOMEM, "Hessian of '%s': out of memory", f->name);
      goto done;
    }
    for (uint32_t j = 0; j < n; j++)
      for (uint32_t p = low->colptr[j]; p < low->colptr[j + 1]; p++) {
        uint32_t i = low->row[p];
        uint32_t id = cnt[(size_t)i * nc + colour[j]] == 1 ? T[(size_t)colour[j] * n + i]
                                                            : T[(size_t)colour[i] * n + j];
        nzv[p] = sx_mk(a->g, id);
      }
    vin[f->n_in].name = "lam";
    vin[f->n_in].n = m;
    vin[f->n_in].x = a->lam;
    char nm[160];
    snprintf(nm, sizeof nm, "hess_%s", f->name);
    d = finish(nm, "hess", f->n_in + 1, vin, low->nnz, nzv, low, err);
    low = NULL;
  }
done:
  attempt_free(&A[0]);
  attempt_free(&A[1]);
  sx_csc_free(h);
  sx_csc_free(low);
  hl_free(colour);
  hl_free(cnt);
  return d;
}

SxFunc *sx_func_gradient(const SxFunc *f, int out, int in, HlError *err) {
  if (check_io(f, out, in, err, "gradient")) return NULL;
  if (f->out_size[out] != 1) {
    hl_error(err, HL_ERR_INPUT, "gradient of '%s': output '%s' has %u elements, expected a scalar", f->name,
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
    hl_error(err, HL_ERR_NOMEM, "gradient of '%s': out of memory", f->name);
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
