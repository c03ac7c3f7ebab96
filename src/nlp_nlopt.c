/* nlp_nlopt.c: the NLopt backend for small dense problems (SLSQP, MMA, BOBYQA). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <nlopt.h>

#include "hypoload/arena.h"
#include "hypoload/nlp.h"
#include "nlp_impl.h"

/* One NLopt inequality c(z) <= 0 or equality c(z) = 0 per bounded side of a row:
 * c = sign * (g[row] - bound). */
typedef struct {
  int row;
  double sign, bound;
} Side;

typedef struct {
  NlpProblem *P;
  const NlpSolveOptions *opt;
  nlopt_opt o;
  double t0;
  int evals, stop_cancel, fatal;
  double *g, *jac; /* m, jac_nnz */
  const int *jr, *jc;
  Side *eq, *in;
  int neq, nin;
} Ctx;

static double objective(unsigned n, const double *x, double *grad, void *ud) {
  Ctx *c = ud;
  double f = HUGE_VAL;
  int rc = nlp_eval_f(c->P, x, &f);
  if (rc == 0 && grad) rc = nlp_eval_grad(c->P, x, grad);
  if (rc < 0) {
    c->fatal = 1;
    nlopt_force_stop(c->o);
  }
  if (rc) f = HUGE_VAL;
  c->evals++;
  const NlpSolveOptions *o = c->opt;
  if (o && o->progress) {
    NlpProgress p = {.iter = c->evals, .obj = f, .elapsed_s = nlp_now() - c->t0};
    if (o->progress(o->progress_ud, &p)) {
      c->stop_cancel = 1;
      nlopt_force_stop(c->o);
    }
  }
  if (o && o->cancel && *o->cancel) {
    c->stop_cancel = 1;
    nlopt_force_stop(c->o);
  }
  return f;
}

static void sides(unsigned mc, double *res, unsigned n, const double *x, double *grad, Ctx *c,
                  const Side *s) {
  int rc = nlp_eval_g(c->P, x, c->g);
  if (rc == 0 && grad) rc = nlp_eval_jac(c->P, x, c->jac);
  if (rc) {
    if (rc < 0) c->fatal = 1;
    nlopt_force_stop(c->o);
    for (unsigned i = 0; i < mc; i++) res[i] = HUGE_VAL;
    return;
  }
  for (unsigned i = 0; i < mc; i++) res[i] = s[i].sign * (c->g[s[i].row] - s[i].bound);
  if (!grad) return;
  memset(grad, 0, sizeof(double) * mc * n);
  /* rows may appear twice (both sides); scan the sparse Jacobian once per side */
  int nnz = nlp_jac_nnz(c->P);
  for (unsigned i = 0; i < mc; i++)
    for (int e = 0; e < nnz; e++)
      if (c->jr[e] == s[i].row) grad[i * n + (unsigned)c->jc[e]] += s[i].sign * c->jac[e];
}

static void cons_eq(unsigned m, double *res, unsigned n, const double *x, double *grad,
                    void *ud) {
  Ctx *c = ud;
  sides(m, res, n, x, grad, c, c->eq);
}
static void cons_in(unsigned m, double *res, unsigned n, const double *x, double *grad,
                    void *ud) {
  Ctx *c = ud;
  sides(m, res, n, x, grad, c, c->in);
}

static double num_option(const NlpSolveOptions *opt, const char *key, double dflt, int *bad) {
  const char *v = nlp_option(opt, key);
  if (!v) return dflt;
  char *end;
  errno = 0;
  double d = strtod(v, &end);
  if (end == v || *end || errno) *bad = 1;
  return d;
}

int nlp_solve_nlopt(NlpProblem *P, const char *algorithm, const NlpSolveOptions *opt,
                    NlpResult *res) {
  HlError err = {0};
  double t0 = nlp_now(), c0 = nlp_cpu_now();
  res->status = NLP_INVALID;
  res->iter = 0;
  res->obj = NAN;
  res->inf_pr = NAN;
  if (!res->z) {
    snprintf(res->message, sizeof res->message, "nlopt: no initial guess (res->z is NULL)");
    return res->status;
  }
  if (nlp_finalize(P, &err)) {
    snprintf(res->message, sizeof res->message, "%.399s", err.msg); /* 399: as before */
    return res->status;
  }
  nlopt_algorithm alg;
  const char *a = algorithm ? algorithm : "";
  if (strcmp(a, "slsqp") == 0) alg = NLOPT_LD_SLSQP;
  else if (strcmp(a, "mma") == 0) alg = NLOPT_LD_MMA;
  else if (strcmp(a, "bobyqa") == 0) alg = NLOPT_LN_BOBYQA;
  else {
    snprintf(res->message, sizeof res->message,
             "nlopt: unknown algorithm '%s' (expected slsqp, mma or bobyqa)", a);
    return res->status;
  }
  int n = nlp_n(P), m = nlp_m(P);
  Ctx c = {.P = P, .opt = opt, .t0 = t0};
  nlp_jac_pattern(P, &c.jr, &c.jc);
  c.g = hl_malloc(sizeof(double) * ((size_t)m + 1));
  c.jac = hl_malloc(sizeof(double) * ((size_t)nlp_jac_nnz(P) + 1));
  c.eq = hl_malloc(sizeof(Side) * ((size_t)m + 1));
  c.in = hl_malloc(sizeof(Side) * (2 * (size_t)m + 1));
  double *lb = hl_malloc(sizeof(double) * ((size_t)n + 1));
  double *ub = hl_malloc(sizeof(double) * ((size_t)n + 1));
  double *tol = hl_malloc(sizeof(double) * (2 * (size_t)m + 1));
  c.o = NULL;
  if (!c.g || !c.jac || !c.eq || !c.in || !lb || !ub || !tol) {
    res->status = NLP_NOMEM;
    snprintf(res->message, sizeof res->message, "nlopt: out of memory");
    goto done;
  }
  const double *gl = nlp_gl(P), *gu = nlp_gu(P);
  for (int r = 0; r < m; r++) {
    if (gl[r] == gu[r]) {
      c.eq[c.neq++] = (Side){r, 1.0, gl[r]};
      continue;
    }
    if (gl[r] > -NLP_INF) c.in[c.nin++] = (Side){r, -1.0, gl[r]};
    if (gu[r] < NLP_INF) c.in[c.nin++] = (Side){r, 1.0, gu[r]};
  }
  if (alg == NLOPT_LN_BOBYQA && c.neq + c.nin > 0) {
    snprintf(res->message, sizeof res->message,
             "nlopt: bobyqa handles bound constraints only; the problem has %d constraint rows "
             "(use slsqp)", m);
    goto done;
  }
  if (alg == NLOPT_LD_MMA && c.neq > 0) {
    snprintf(res->message, sizeof res->message,
             "nlopt: mma handles inequality constraints only; row %d is an equality (use slsqp)",
             c.eq[0].row);
    goto done;
  }
  c.o = nlopt_create(alg, (unsigned)n);
  if (!c.o) {
    res->status = NLP_NOMEM;
    snprintf(res->message, sizeof res->message, "nlopt: could not create the optimiser");
    goto done;
  }
  for (int i = 0; i < n; i++) {
    lb[i] = nlp_zl(P)[i] <= -NLP_INF ? -HUGE_VAL : nlp_zl(P)[i];
    ub[i] = nlp_zu(P)[i] >= NLP_INF ? HUGE_VAL : nlp_zu(P)[i];
    if (res->z[i] < lb[i]) res->z[i] = lb[i];
    if (res->z[i] > ub[i]) res->z[i] = ub[i];
  }
  nlopt_set_lower_bounds(c.o, lb);
  nlopt_set_upper_bounds(c.o, ub);
  nlopt_set_min_objective(c.o, objective, &c);
  int bad = 0;
  double ctol = num_option(opt, "constraint_tol", 1e-8, &bad);
  for (int i = 0; i < 2 * m; i++) tol[i] = ctol;
  if (c.neq && nlopt_add_equality_mconstraint(c.o, (unsigned)c.neq, cons_eq, &c, tol) < 0) bad = 2;
  if (c.nin && nlopt_add_inequality_mconstraint(c.o, (unsigned)c.nin, cons_in, &c, tol) < 0)
    bad = 2;
  nlopt_set_xtol_rel(c.o, num_option(opt, "xtol_rel", 1e-10, &bad));
  nlopt_set_ftol_rel(c.o, num_option(opt, "ftol_rel", 0, &bad));
  nlopt_set_ftol_abs(c.o, num_option(opt, "ftol_abs", 0, &bad));
  nlopt_set_maxeval(c.o, (int)num_option(opt, "maxeval", 10000, &bad));
  double mt = num_option(opt, "maxtime", 0, &bad);
  if (opt && opt->max_wall_s > 0 && (mt <= 0 || opt->max_wall_s < mt)) mt = opt->max_wall_s;
  if (mt > 0) nlopt_set_maxtime(c.o, mt);
  for (int i = 0; opt && i < opt->n_options; i++) {
    const char *k = opt->options[i].key ? opt->options[i].key : "";
    if (strcmp(k, "xtol_rel") && strcmp(k, "ftol_rel") && strcmp(k, "ftol_abs") &&
        strcmp(k, "maxeval") && strcmp(k, "maxtime") && strcmp(k, "constraint_tol")) {
      snprintf(res->message, sizeof res->message,
               "nlopt: unknown option '%s' (expected xtol_rel, ftol_rel, ftol_abs, maxeval, "
               "maxtime or constraint_tol)", k);
      goto done;
    }
  }
  if (bad) {
    snprintf(res->message, sizeof res->message, "nlopt: an option value is not a number");
    goto done;
  }
  nlp_eval_reset(P);
  double f = NAN;
  nlopt_result r = nlopt_optimize(c.o, res->z, &f);
  res->obj = f;
  res->iter = c.evals;
  switch (r) {
  case NLOPT_SUCCESS:
  case NLOPT_STOPVAL_REACHED:
  case NLOPT_FTOL_REACHED: res->status = NLP_CONVERGED; break;
  case NLOPT_XTOL_REACHED: res->status = NLP_STOPPED_XTOL; break;
  case NLOPT_MAXEVAL_REACHED: res->status = NLP_MAX_ITER; break;
  case NLOPT_MAXTIME_REACHED: res->status = NLP_TIME_LIMIT; break;
  case NLOPT_INVALID_ARGS: res->status = NLP_INVALID; break;
  case NLOPT_OUT_OF_MEMORY: res->status = NLP_NOMEM; break;
  case NLOPT_ROUNDOFF_LIMITED: res->status = NLP_SMALL_STEP; break;
  case NLOPT_FORCED_STOP:
    res->status = c.fatal ? NLP_EVAL_ERROR : c.stop_cancel ? NLP_CANCELLED : NLP_EVAL_ERROR;
    break;
  default: res->status = NLP_SOLVER_ERROR; break;
  }
  res->eval_s = nlp_eval_seconds(P);
  res->eval_cpu_s = nlp_eval_cpu_seconds(P);
  res->cpu_s = nlp_cpu_now() - c0;
  res->wall_s = nlp_now() - t0;
  int wr, wv;
  if (nlp_eval_g(P, res->z, c.g) == 0) {
    res->inf_pr = nlp_violation(P, res->z, c.g, &wr, &wv);
    if (res->g) memcpy(res->g, c.g, sizeof(double) * (size_t)m);
  }
  /* a "converged" point that violates its constraints is reported as infeasible */
  if (res->status >= 0 && m > 0 && !(res->inf_pr <= 1e3 * ctol + 1e-6)) res->status = NLP_INFEASIBLE;
  nlp_result_message(P, res, NULL);
done:
  if (c.o) nlopt_destroy(c.o);
  hl_free(c.g);
  hl_free(c.jac);
  hl_free(c.eq);
  hl_free(c.in);
  hl_free(lb);
  hl_free(ub);
  hl_free(tol);
  return res->status;
}
