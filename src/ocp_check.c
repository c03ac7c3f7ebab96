/* ocp_check.c: forward simulation of an explicit-dynamics solution with CVODES, measured
 * against the collocated states. */
#include <math.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ocp.h"
#include "hypoload/ode.h"
#include "ocp_impl.h"

/* Forward simulation: interval by interval (controls are discontinuous at mesh points), the
 * right-hand side using the interval's control whatever time CVODES probes. */
typedef struct {
  const OcpProblem *O;
  const OcpSolution *s;
  int k;
  double *w, *u, *dv, *pv;
} SimCtx;

static int sim_rhs(double t, const double *y, double *yd, void *ud) {
  SimCtx *c = ud;
  const OcpProblem *O = c->O;
  int d = O->deg;
  double h = (c->s->tf - c->s->t0) / O->N;
  double sl = (t - (c->s->t0 + c->k * h)) / h, l[OCP_MAX_DEGREE + 1];
  ocp_radau_basis(d, O->tau, sl, l);
  for (int i = 0; i < O->nd; i++) {
    double v = 0;
    for (int r = 0; r <= d; r++) v += l[r] * O->data[((size_t)c->k * d + r) * O->nd + i];
    c->dv[i] = v;
  }
  const double *in[5] = {y, c->u, c->pv, c->dv, &t};
  double *out[1] = {yd};
  sx_func_eval(O->f_ode, in, out, c->w);
  return 0;
}

/* The forward simulation of ocp_verify_explicit (restart = 0: one trajectory from X_00) and
 * ocp_verify_local (restart = 1: every interval from its collocated X_k0): dev[i] the largest
 * |x_sim,i - x_i| of state i over the collocation points, at[i] the state point where it is. */
static int simulate(OcpProblem *O, const OcpSolution *s, int restart, double *dev, int *at) {
  if (!O->f_ode) return ocp_fail(O, HL_ERR_INPUT, "ocp: verification needs explicit dynamics");
  if (!s->x) return ocp_fail(O, HL_ERR_INPUT, "ocp: verification needs a solution");
  int nx = O->nx, d = O->deg;
  SimCtx c = {O, s, 0, NULL, NULL, NULL, NULL};
  c.w = hl_malloc(sizeof(double) * (sx_func_work(O->f_ode) + 1));
  c.dv = hl_malloc(sizeof(double) * ((size_t)O->nd + 1));
  double *y = hl_malloc(sizeof(double) * (size_t)nx);
  int rc = HL_OK;
  if (!c.w || !c.dv || !y) {
    rc = ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
    goto done;
  }
  for (int i = 0; i < nx; i++) dev[i] = 0, at[i] = 0;
  c.pv = s->p;
  memcpy(y, s->x, sizeof(double) * (size_t)nx);
  OdeSpec sp = {.n = nx, .rhs = sim_rhs, .ud = &c, .rtol = 1e-10, .atol = 1e-10};
  HlError err = {0};
  OdeSolver *ode = ode_new(&sp, s->t0, y, &err);
  if (!ode) {
    rc = ocp_fail(O, HL_ERR_NUMERIC, "ocp: %s", err.msg);
    goto done;
  }
  double h = (s->tf - s->t0) / O->N;
  for (int k = 0; k < O->N; k++) {
    c.k = k;
    c.u = s->u + (size_t)k * O->nu;
    if (restart) memcpy(y, s->x + (size_t)k * d * nx, sizeof(double) * (size_t)nx);
    ode_reinit(ode, s->t0 + k * h, y);
    for (int j = 1; j <= d; j++) {
      double t;
      int st = ode_advance(ode, s->t0 + (k + O->tau[j]) * h, &t, y);
      if (st < 0) {
        rc = ocp_fail(O, HL_ERR_NUMERIC, "ocp: forward simulation: %s", ode_message(ode));
        ode_free(ode);
        goto done;
      }
      const double *xr = s->x + ((size_t)k * d + j) * nx;
      for (int i = 0; i < nx; i++)
        if (fabs(y[i] - xr[i]) > dev[i]) dev[i] = fabs(y[i] - xr[i]), at[i] = k * d + j;
    }
  }
  ode_free(ode);
done:
  hl_free(c.w);
  hl_free(c.dv);
  hl_free(y);
  return rc;
}

int ocp_verify_explicit(OcpProblem *O, const OcpSolution *s, double *max_dev) {
  *max_dev = NAN;
  int nx = O->nx > 0 ? O->nx : 1;
  double *dev = hl_malloc(sizeof(double) * (size_t)nx);
  int *at = hl_malloc(sizeof(int) * (size_t)nx);
  int rc = dev && at ? simulate(O, s, 0, dev, at) : ocp_fail(O, HL_ERR_NOMEM, "ocp: out of memory");
  if (rc == HL_OK) {
    *max_dev = 0;
    for (int i = 0; i < O->nx; i++) *max_dev = fmax(*max_dev, dev[i]);
  }
  hl_free(dev);
  hl_free(at);
  return rc;
}

int ocp_verify_local(OcpProblem *O, const OcpSolution *s, double *dev, int *at) { return simulate(O, s, 1, dev, at); }
