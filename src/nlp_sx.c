/* nlp_sx.c: local NLP functions and whole NLPs from expression graphs (value, sparse Jacobian,
 * Lagrangian Hessian compiled once). */
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/nlp.h"
#include "hypoload/sx.h"
#include "nlp_impl.h"

struct NlpSxFn {
  NlpFn fn;
  SxFunc *f, *J, *H;
  int *jr, *jc, *hr, *hc;
  double *wf, *wj, *wh; /* workspaces (evaluation is single-threaded per function) */
  char **names;
};

static int sx_eval(void *ctx, const double *in, double *out) {
  NlpSxFn *c = ctx;
  const double *ins[1] = {in};
  double *outs[1] = {out};
  sx_func_eval(c->f, ins, outs, c->wf);
  return 0;
}

static int sx_jac(void *ctx, const double *in, double *jv) {
  NlpSxFn *c = ctx;
  const double *ins[1] = {in};
  double *outs[1] = {jv};
  sx_func_eval(c->J, ins, outs, c->wj);
  return 0;
}

static int sx_hess(void *ctx, const double *in, const double *w, double *hv) {
  NlpSxFn *c = ctx;
  const double *ins[2] = {in, w};
  double *outs[1] = {hv};
  sx_func_eval(c->H, ins, outs, c->wh);
  return 0;
}

NlpSxFn *nlp_sxfn_free(NlpSxFn *c) {
  if (!c) return NULL;
  sx_func_free(c->f);
  sx_func_free(c->J);
  sx_func_free(c->H);
  void *p[] = {c->jr, c->jc, c->hr, c->hc, c->wf, c->wj, c->wh};
  for (size_t i = 0; i < sizeof p / sizeof p[0]; i++) hl_free(p[i]);
  if (c->names)
    for (int i = 0; i < c->fn.n_out; i++) hl_free(c->names[i]);
  hl_free(c->names);
  hl_free(c);
  return NULL;
}

const NlpFn *nlp_sxfn(const NlpSxFn *f) { return &f->fn; }

/* Triplets of a CSC pattern as int arrays (row, col). */
static int csc_triplets(const SxCsc *s, int **r, int **c) {
  *r = hl_malloc(sizeof(int) * ((size_t)s->nnz + 1));
  *c = hl_malloc(sizeof(int) * ((size_t)s->nnz + 1));
  if (!*r || !*c) return -1;
  sx_csc_triplets(s, 0, *r, *c);
  return 0;
}

NlpSxFn *nlp_sxfn_new(const char *name, uint32_t n_in, const Sx *in, uint32_t n_out, const Sx *out,
                      int want_hess, const char *const *out_names, HlError *err) {
  HlError se = {0};
  NlpSxFn *c = hl_calloc(1, sizeof *c);
  if (!c) {
    hl_error(err, HL_ERR_NOMEM, "nlp: out of memory");
    return NULL;
  }
  c->fn.n_in = (int)n_in;
  c->fn.n_out = (int)n_out; /* before the names, which nlp_sxfn_free walks by n_out */
  SxVec vi = {"w", n_in, in}, vo = {"out", n_out, out};
  c->f = sx_func_new(name ? name : "nlpfn", 1, &vi, 1, &vo, &se);
  if (!c->f) goto sxfail;
  c->J = sx_func_jacobian(c->f, 0, 0, &se);
  if (!c->J) goto sxfail;
  const SxCsc *jp = sx_func_out_sparsity(c->J, 0);
  if (!jp || csc_triplets(jp, &c->jr, &c->jc)) goto oom;
  /* sx triplets are (row, col) of the (n_out x n_in) Jacobian */
  c->fn.jac_nnz = (int)jp->nnz;
  if (want_hess) {
    c->H = sx_func_hessian(c->f, 0, 0, &se);
    if (!c->H) goto sxfail;
    const SxCsc *hp = sx_func_out_sparsity(c->H, 0);
    if (!hp || csc_triplets(hp, &c->hr, &c->hc)) goto oom;
    c->fn.hess_nnz = (int)hp->nnz;
    c->wh = hl_malloc(sizeof(double) * (sx_func_work(c->H) + 1));
    if (!c->wh) goto oom;
  }
  c->wf = hl_malloc(sizeof(double) * (sx_func_work(c->f) + 1));
  c->wj = hl_malloc(sizeof(double) * (sx_func_work(c->J) + 1));
  if (!c->wf || !c->wj) goto oom;
  if (out_names) {
    c->names = hl_calloc(n_out + 1, sizeof(char *));
    if (!c->names) goto oom;
    for (uint32_t i = 0; i < n_out; i++) {
      const char *s = out_names[i] ? out_names[i] : "";
      size_t n = strlen(s);
      c->names[i] = hl_malloc(n + 1);
      if (!c->names[i]) goto oom;
      memcpy(c->names[i], s, n + 1);
    }
  }
  c->fn.jac_row = c->jr;
  c->fn.jac_col = c->jc;
  c->fn.hess_row = c->hr;
  c->fn.hess_col = c->hc;
  c->fn.eval = sx_eval;
  c->fn.jac = sx_jac;
  c->fn.hess = want_hess ? sx_hess : NULL;
  c->fn.ctx = c;
  c->fn.out_names = (const char *const *)c->names;
  return c;
sxfail:
  hl_error(err, se.code < 0 ? se.code : HL_ERR_INTERNAL,
           "nlp: building '%s' from expressions failed: %s", name ? name : "nlpfn",
           se.msg[0] ? se.msg : hl_status_message(se.code));
  return nlp_sxfn_free(c);
oom:
  hl_error(err, HL_ERR_NOMEM, "nlp: out of memory compiling '%s'", name ? name : "nlpfn");
  return nlp_sxfn_free(c);
}

int nlp_sxfn_compile(NlpSxFn *c, const SxCodegenOpts *opts, HlError *err) {
  HlError se = {0};
  SxFunc *fs[3] = {c->f, c->J, c->H};
  int worst = 0;
  for (int i = 0; i < 3; i++) {
    if (!fs[i]) continue;
    int rc = sx_func_compile(fs[i], opts, &se);
    if (rc < 0) { return hl_error(err, rc, "nlp: code generation failed: %s", se.msg); }
    if (rc > worst) worst = rc;
  }
  return worst;
}

static void free_sxfn(void *p) { nlp_sxfn_free(p); }

NlpProblem *nlp_from_sx(uint32_t nx, const Sx *x, uint32_t np, const Sx *p, const double *pval,
                        Sx f, uint32_t ng, const Sx *g, HlError *err) {
  uint32_t nin = nx + np;
  Sx *in = hl_malloc(sizeof(Sx) * (nin + 1));
  Sx *out = hl_malloc(sizeof(Sx) * (ng + 2));
  int *rows = hl_malloc(sizeof(int) * (ng + 2));
  int *ptr = hl_malloc(sizeof(int) * (nin + 2));
  int *var = hl_malloc(sizeof(int) * (nx + 1));
  double *coef = hl_malloc(sizeof(double) * (nx + 1));
  double *b = hl_calloc(nin + 1, sizeof(double));
  NlpProblem *P = NULL;
  NlpSxFn *fn = NULL;
  if (!in || !out || !rows || !ptr || !var || !coef || !b) {
    hl_error(err, HL_ERR_NOMEM, "nlp: out of memory");
    goto done;
  }
  for (uint32_t i = 0; i < nx; i++) in[i] = x[i];
  for (uint32_t j = 0; j < np; j++) in[nx + j] = p[j];
  out[0] = f;
  rows[0] = NLP_ROW_OBJ;
  for (uint32_t r = 0; r < ng; r++) {
    out[r + 1] = g[r];
    rows[r + 1] = (int)r;
  }
  fn = nlp_sxfn_new("nlp", nin, in, ng + 1, out, 1, NULL, err);
  if (!fn) goto done;
  P = nlp_new((int)nx, (int)ng);
  if (!P || nlp_own(P, fn, free_sxfn)) {
    hl_error(err, HL_ERR_NOMEM, "nlp: out of memory");
    nlp_sxfn_free(fn);
    P = nlp_free(P);
    goto done;
  }
  nlp_set_sx_nx(P, (int)nx);
  int blk = nlp_add_block(P, nlp_sxfn(fn), rows, NULL, "nlp");
  for (uint32_t i = 0; i <= nin; i++) ptr[i] = (int)(i < nx ? i : nx);
  for (uint32_t i = 0; i < nx; i++) {
    var[i] = (int)i;
    coef[i] = 1;
  }
  for (uint32_t j = 0; j < np; j++) b[nx + j] = pval ? pval[j] : 0;
  NlpInMap map = {b, ptr, var, coef};
  if (blk < 0 || nlp_add_instance(P, blk, 0, 1.0, &map, -1)) {
    hl_error(err, HL_ERR_INTERNAL, "nlp: could not assemble the problem");
    P = nlp_free(P);
  }
done:
  hl_free(in);
  hl_free(out);
  hl_free(rows);
  hl_free(ptr);
  hl_free(var);
  hl_free(coef);
  hl_free(b);
  return P;
}
