/* ode_sx.c: ODE right-hand sides, Jacobians and root functions from expression graphs. */
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ode.h"
#include "hypoload/sx.h"

struct OdeSx {
  uint32_t n, np, nr;
  SxFunc *f, *J, *g; /* inputs (t, y, p) */
  const SxCsc *jp;   /* pattern of J's output (n x n, CSC) */
  int *colptr, *row; /* the same as int, for OdeSpec */
  double *p, *w, *jv;
};

OdeSx *ode_sx_free(OdeSx *s) {
  if (!s) return NULL;
  sx_func_free(s->f);
  sx_func_free(s->J);
  sx_func_free(s->g);
  hl_free(s->p);
  hl_free(s->w);
  hl_free(s->jv);
  hl_free(s->colptr);
  hl_free(s->row);
  hl_free(s);
  return NULL;
}

static int rhs(double t, const double *y, double *yd, void *ud) {
  OdeSx *s = ud;
  const double *in[3] = {&t, y, s->p};
  double *out[1] = {yd};
  sx_func_eval(s->f, in, out, s->w);
  return 0;
}

static int jac(double t, const double *y, double *Jd, void *ud) {
  OdeSx *s = ud;
  const double *in[3] = {&t, y, s->p};
  double *out[1] = {s->jv};
  sx_func_eval(s->J, in, out, s->w);
  const SxCsc *c = s->jp;
  for (uint32_t j = 0; j < c->ncol; j++)
    for (uint32_t e = c->colptr[j]; e < c->colptr[j + 1]; e++)
      Jd[(size_t)j * s->n + c->row[e]] = s->jv[e];
  return 0;
}

static int jac_sparse(double t, const double *y, double *values, void *ud) {
  OdeSx *s = ud;
  const double *in[3] = {&t, y, s->p};
  double *out[1] = {values};
  sx_func_eval(s->J, in, out, s->w);
  return 0;
}

static int roots(double t, const double *y, double *gv, void *ud) {
  OdeSx *s = ud;
  const double *in[3] = {&t, y, s->p};
  double *out[1] = {gv};
  sx_func_eval(s->g, in, out, s->w);
  return 0;
}

OdeSx *ode_sx_new(Sx t, uint32_t n, const Sx *y, const Sx *ydot, uint32_t np, const Sx *p,
                  uint32_t n_roots, const Sx *rts, HlError *err) {
  HlError se = {0};
  OdeSx *s = hl_calloc(1, sizeof *s);
  if (!s) {
    hl_error(err, HL_ERR_NOMEM, "ode: out of memory");
    return NULL;
  }
  s->n = n;
  s->np = np;
  s->nr = n_roots;
  SxVec in[3] = {{"t", 1, &t}, {"y", n, y}, {"p", np, p}};
  SxVec out = {"ydot", n, ydot};
  s->f = sx_func_new("ode_rhs", 3, in, 1, &out, &se);
  if (!s->f) goto sxfail;
  s->J = sx_func_jacobian(s->f, 0, 1, &se);
  if (!s->J) goto sxfail;
  s->jp = sx_func_out_sparsity(s->J, 0);
  if (n_roots > 0) {
    SxVec ro = {"roots", n_roots, rts};
    s->g = sx_func_new("ode_roots", 3, in, 1, &ro, &se);
    if (!s->g) goto sxfail;
  }
  size_t w = sx_func_work(s->f);
  if (sx_func_work(s->J) > w) w = sx_func_work(s->J);
  if (s->g && sx_func_work(s->g) > w) w = sx_func_work(s->g);
  s->w = hl_malloc(sizeof(double) * (w + 1));
  s->jv = hl_malloc(sizeof(double) * ((size_t)(s->jp ? s->jp->nnz : 0) + 1));
  s->p = hl_calloc((size_t)np + 1, sizeof(double));
  if (!s->w || !s->jv || !s->p || !s->jp) {
    hl_error(err, HL_ERR_NOMEM, "ode: out of memory");
    return ode_sx_free(s);
  }
  s->colptr = hl_malloc(sizeof(int) * ((size_t)n + 1));
  s->row = hl_malloc(sizeof(int) * ((size_t)s->jp->nnz + 1));
  if (!s->colptr || !s->row) {
    hl_error(err, HL_ERR_NOMEM, "ode: out of memory");
    return ode_sx_free(s);
  }
  for (uint32_t j = 0; j <= n; j++) s->colptr[j] = (int)s->jp->colptr[j];
  for (uint32_t e = 0; e < s->jp->nnz; e++) s->row[e] = (int)s->jp->row[e];
  return s;
sxfail:
  hl_error(err, se.code < 0 ? se.code : HL_ERR_INTERNAL,
           "ode: right-hand side from expressions: %s",
           se.msg[0] ? se.msg : hl_status_message(se.code));
  return ode_sx_free(s);
}

void ode_sx_spec(OdeSx *s, OdeSpec *spec) {
  spec->n = (int)s->n;
  spec->rhs = rhs;
  spec->jac = jac;
  spec->jac_nnz = (int)s->jp->nnz;
  spec->jac_colptr = s->colptr;
  spec->jac_row = s->row;
  spec->jac_sparse = jac_sparse;
  spec->ud = s;
  spec->n_roots = (int)s->nr;
  spec->roots = s->nr ? roots : NULL;
}

double *ode_sx_params(OdeSx *s) { return s->p; }
