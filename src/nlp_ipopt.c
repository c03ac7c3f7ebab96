/* nlp_ipopt.c: the IPOPT backend (Ipopt 3.11 C interface), with progress, limits and timing. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <IpStdCInterface.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "hypoload/arena.h"
#include "hypoload/nlp.h"
#include "nlp_impl.h"

enum { STOP_NONE, STOP_TIME, STOP_CANCEL, STOP_FATAL };

typedef struct {
  NlpProblem *P;
  const NlpSolveOptions *opt;
  double t0;
  int iter;
  int stop;
  int fatal;   /* a callback returned a fatal error */
  int hess_ok; /* the problem has exact second derivatives */
} Ctx;

/* Bool result for IPOPT: FALSE makes it backtrack (recoverable) or, after a fatal error, the
 * next intermediate callback stops the solve. */
static Bool ok(Ctx *c, int rc) {
  if (rc < 0) c->fatal = 1;
  return rc == 0;
}

static Bool cb_f(Index n, Number *x, Bool new_x, Number *obj, UserDataPtr ud) {
  Ctx *c = ud;
  return ok(c, nlp_eval_f(c->P, x, obj));
}

static Bool cb_grad(Index n, Number *x, Bool new_x, Number *grad, UserDataPtr ud) {
  Ctx *c = ud;
  return ok(c, nlp_eval_grad(c->P, x, grad));
}

static Bool cb_g(Index n, Number *x, Bool new_x, Index m, Number *g, UserDataPtr ud) {
  Ctx *c = ud;
  return ok(c, nlp_eval_g(c->P, x, g));
}

static Bool cb_jac(Index n, Number *x, Bool new_x, Index m, Index nnz, Index *row, Index *col,
                   Number *val, UserDataPtr ud) {
  Ctx *c = ud;
  if (!val) {
    const int *r, *cc;
    nlp_jac_pattern(c->P, &r, &cc);
    memcpy(row, r, sizeof(int) * (size_t)nnz);
    memcpy(col, cc, sizeof(int) * (size_t)nnz);
    return TRUE;
  }
  return ok(c, nlp_eval_jac(c->P, x, val));
}

/* Ipopt 3.11 refuses a NULL Hessian callback even with limited-memory, so there is always one;
 * without exact second derivatives it is never asked for values. */
static Bool cb_hess(Index n, Number *x, Bool new_x, Number sigma, Index m, Number *lambda,
                    Bool new_lambda, Index nnz, Index *row, Index *col, Number *val,
                    UserDataPtr ud) {
  Ctx *c = ud;
  if (!val) {
    if (!c->hess_ok) return TRUE;
    const int *r, *cc;
    nlp_hess_pattern(c->P, &r, &cc);
    memcpy(row, r, sizeof(int) * (size_t)nnz);
    memcpy(col, cc, sizeof(int) * (size_t)nnz);
    return TRUE;
  }
  if (!c->hess_ok) return FALSE;
  return ok(c, nlp_eval_hess(c->P, x, sigma, lambda, val));
}

static Bool cb_iter(Index mode, Index iter, Number obj, Number inf_pr, Number inf_du, Number mu,
                    Number d_norm, Number reg, Number alpha_du, Number alpha_pr, Index ls,
                    UserDataPtr ud) {
  Ctx *c = ud;
  c->iter = iter;
  double el = nlp_now() - c->t0;
  if (c->fatal) {
    c->stop = STOP_FATAL;
    return FALSE;
  }
  const NlpSolveOptions *o = c->opt;
  if (o && o->progress) {
    NlpProgress p = {.iter = iter, .obj = obj, .inf_pr = inf_pr, .inf_du = inf_du, .mu = mu,
                     .elapsed_s = el, .restoration = mode == RestorationPhaseMode};
    if (o->progress(o->progress_ud, &p)) {
      c->stop = STOP_CANCEL;
      return FALSE;
    }
  }
  if (o && o->cancel && *o->cancel) {
    c->stop = STOP_CANCEL;
    return FALSE;
  }
  if (o && o->max_wall_s > 0 && el > o->max_wall_s) {
    c->stop = STOP_TIME;
    return FALSE;
  }
  return TRUE;
}

/* IPOPT options whose values are integers (3.11 names); other numeric values go as reals. */
static const char *const int_options[] = {
    "max_iter", "print_level", "file_print_level", "print_frequency_iter", "acceptable_iter",
    "limited_memory_max_history", "limited_memory_max_skipping", "mumps_mem_percent",
    "mumps_permuting_scaling", "mumps_pivot_order", "mumps_scaling", "max_soc",
    "max_refinement_steps", "min_refinement_steps", "watchdog_shortened_iter_trigger",
    "watchdog_trial_iter_max", "max_resto_iter", "accept_after_max_steps", "max_filter_resets",
    "filter_reset_trigger", "quality_function_max_section_steps", "num_linear_variables",
    "ma57_pivot_order", "ma57_block_size", "ma57_node_amalgamation", "ma57_small_pivot_flag",
    "ma86_print_level", "ma86_nemin", "ma97_print_level", "ma97_nemin", "pardiso_max_iter",
    "pardiso_msglvl", "pardiso_max_iterative_refinement_steps", "pardiso_max_droptol_corrections",
    "print_frequency_time", "limited_memory_max_history", NULL};

static int is_int_option(const char *k) {
  for (int i = 0; int_options[i]; i++)
    if (strcmp(int_options[i], k) == 0) return 1;
  return 0;
}

/* Sets one option; returns 0 or HL_ERR_INPUT with a message. */
static int set_option(IpoptProblem ip, const char *key, const char *val, HlError *err) {
  char *end;
  errno = 0;
  double d = strtod(val, &end);
  int numeric = end != val && *end == '\0' && errno == 0;
  Bool r;
  if (numeric && is_int_option(key)) {
    if (d != floor(d) || fabs(d) > 2e9) {
      return hl_error(err, HL_ERR_INPUT, "ipopt option '%s' expects an integer, got '%s'", key,
                      val);
    }
    r = AddIpoptIntOption(ip, (char *)key, (Int)d);
  } else if (numeric) {
    r = AddIpoptNumOption(ip, (char *)key, d);
  } else {
    r = AddIpoptStrOption(ip, (char *)key, (char *)val);
  }
  if (!r) {
    return hl_error(err, HL_ERR_INPUT,
                    "ipopt rejected option '%s' = '%s' (unknown name or invalid value)", key, val);
  }
  return 0;
}

/* MUMPS's automatic fill-reducing ordering (mumps_pivot_order 7, IPOPT's default) picks SCOTCH
 * for these KKT matrices, and Debian's SCOTCH 7 orders with one thread per core, whose result
 * depends on the threads' timing: the same problem then got a slightly different ordering, so
 * different rounding, a different IPOPT path and sometimes a different local optimum from one
 * run to the next (docs/PERFORMANCE.md "The default study"). One SCOTCH thread makes a solve
 * reproducible and costs nothing measurable (the ordering is computed once per solve); SCOTCH
 * stays, being the fastest ordering here. Set before the solve, so before SCOTCH first reads it;
 * a value the user set is kept. */
static void reproducible_ordering(void) { setenv("SCOTCH_PTHREAD_NUMBER", "1", 0); }

/* MUMPS allocates the workspace of every factorization anew and frees it after. glibc serves
 * blocks that large by mmap and unmaps them on free (and trims a heap top above 128 KiB), so
 * every factorization wrote to fresh pages, which the kernel faults in and zeroes first: about
 * a third of the CPU of a 3-D solve (docs/PERFORMANCE.md "Tracking at 3-D scale"). For the
 * solve, large blocks come from the heap and freed memory stays there for the next
 * factorization; after it glibc's defaults are back (M_MMAP_MAX 65536, M_TRIM_THRESHOLD 128 KiB)
 * and the heap is trimmed. Only where the memory sits changes, not what is computed. */
static void solve_memory(int during) {
#ifdef __GLIBC__
  if (during) {
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT_MAX);
  } else {
    mallopt(M_MMAP_MAX, 65536);
    mallopt(M_TRIM_THRESHOLD, 128 * 1024);
    malloc_trim(0);
  }
#else
  (void)during;
#endif
}

static int map_status(enum ApplicationReturnStatus s, int stop) {
  switch (s) {
  case Solve_Succeeded: return NLP_CONVERGED;
  case Solved_To_Acceptable_Level: return NLP_ACCEPTABLE;
  case Infeasible_Problem_Detected: return NLP_INFEASIBLE;
  case Search_Direction_Becomes_Too_Small: return NLP_SMALL_STEP;
  case Diverging_Iterates: return NLP_DIVERGING;
  case User_Requested_Stop:
    return stop == STOP_TIME ? NLP_TIME_LIMIT : stop == STOP_FATAL ? NLP_EVAL_ERROR
                                                                    : NLP_CANCELLED;
  case Feasible_Point_Found: return NLP_FEASIBLE;
  case Maximum_Iterations_Exceeded: return NLP_MAX_ITER;
  case Restoration_Failed: return NLP_RESTORATION_FAILED;
  case Error_In_Step_Computation: return NLP_STEP_ERROR;
  case Maximum_CpuTime_Exceeded: return NLP_TIME_LIMIT;
  case Not_Enough_Degrees_Of_Freedom: return NLP_TOO_FEW_DOF;
  case Invalid_Problem_Definition: return NLP_INVALID;
  case Invalid_Option: return NLP_INVALID;
  case Invalid_Number_Detected: return NLP_EVAL_ERROR;
  case Insufficient_Memory: return NLP_NOMEM;
  default: return NLP_SOLVER_ERROR;
  }
}

int nlp_solve_ipopt(NlpProblem *P, const NlpSolveOptions *opt, NlpResult *res) {
  HlError err = {0};
  double t0 = nlp_now(), c0 = nlp_cpu_now();
  res->status = NLP_INVALID;
  res->iter = 0;
  res->obj = NAN;
  res->eval_s = 0;
  res->inf_pr = NAN;
  if (!res->z) {
    snprintf(res->message, sizeof res->message, "ipopt: no initial guess (res->z is NULL)");
    return res->status;
  }
  if (nlp_finalize(P, &err)) {
    snprintf(res->message, sizeof res->message, "%.399s", err.msg); /* 399: as before */
    return res->status;
  }
  int n = nlp_n(P), m = nlp_m(P);
  Ctx c = {.P = P, .opt = opt, .t0 = t0, .hess_ok = nlp_has_hess(P)};
  const char *ha = nlp_option(opt, "hessian_approximation");
  if (ha && strcmp(ha, "limited-memory") == 0) c.hess_ok = 0;
  IpoptProblem ip = CreateIpoptProblem(n, nlp_zl(P), nlp_zu(P), m, nlp_gl(P), nlp_gu(P),
                                       nlp_jac_nnz(P), c.hess_ok ? nlp_hess_nnz(P) : 0, 0, cb_f,
                                       cb_g, cb_grad, cb_jac, cb_hess);
  if (!ip) {
    res->status = NLP_NOMEM;
    snprintf(res->message, sizeof res->message, "ipopt: could not create the problem");
    return res->status;
  }
  AddIpoptIntOption(ip, "print_level", 0);
  AddIpoptStrOption(ip, "sb", "yes");
  if (!c.hess_ok) AddIpoptStrOption(ip, "hessian_approximation", "limited-memory");
  for (int i = 0; opt && i < opt->n_options; i++) {
    if (!opt->options[i].key || !opt->options[i].value ||
        set_option(ip, opt->options[i].key, opt->options[i].value, &err)) {
      if (!err.msg[0]) hl_error(&err, HL_ERR_INPUT, "ipopt: option %d has no key or value", i);
      FreeIpoptProblem(ip);
      snprintf(res->message, sizeof res->message, "%.399s", err.msg); /* 399: as before */
      return res->status;
    }
  }
  SetIntermediateCallback(ip, cb_iter);
  nlp_eval_reset(P);
  reproducible_ordering();
  double obj = NAN;
  solve_memory(1);
  enum ApplicationReturnStatus s =
      IpoptSolve(ip, res->z, res->g, &obj, res->lambda, res->zl_mult, res->zu_mult, &c);
  FreeIpoptProblem(ip);
  solve_memory(0);
  res->status = map_status(s, c.stop);
  if (c.fatal && res->status < 0) res->status = NLP_EVAL_ERROR;
  res->obj = obj;
  res->iter = c.iter;
  res->eval_s = nlp_eval_seconds(P);
  res->eval_cpu_s = nlp_eval_cpu_seconds(P);
  res->cpu_s = nlp_cpu_now() - c0;
  res->wall_s = nlp_now() - t0;
  char detail[64] = "";
  if (res->status == NLP_TIME_LIMIT && opt && opt->max_wall_s > 0)
    snprintf(detail, sizeof detail, "limit %.3g s", opt->max_wall_s);
  nlp_result_message(P, res, detail);
  if (isnan(res->inf_pr)) {
    int wr, wv;
    double *g = res->g;
    double *tmp = NULL;
    if (!g && m > 0) {
      tmp = hl_malloc(sizeof(double) * (size_t)m);
      if (tmp && nlp_eval_g(P, res->z, tmp) == 0) g = tmp;
    }
    if (g || m == 0) res->inf_pr = nlp_violation(P, res->z, g, &wr, &wv);
    hl_free(tmp);
  }
  return res->status;
}
