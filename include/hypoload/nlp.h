/* nlp.h: nonlinear programs built from repeated local functions, and their solvers.
 *
 *   minimise   f(z)   subject to   gl <= g(z) <= gu,   zl <= z <= zu        (z in R^n, g in R^m)
 *
 * An NLP is assembled from *blocks*. A block is one local function phi: R^n_in -> R^n_out with
 * its own sparse Jacobian and Lagrangian-Hessian pattern (NlpFn); it is used at many
 * *instances* (collocation points, intervals, ...). Each instance feeds the function an affine
 * image of the global variables,
 *
 *   w_c = b_c + sum_a coef_a * z[var_a]          (c = 0..n_in-1, the "input map"),
 *
 * and sends each output to a constraint row (row0 + out_row[i], times out_scale[i]) or into the
 * objective (out_row[i] == NLP_ROW_OBJ, times out_scale[i] and the instance's weight). Because
 * every input is affine in z, variable scaling, time-varying data (constants in b), time of a
 * point (t0 + c*tf) and collocation sums (sum_r C[r][j] X_r) are all expressed by the map, and
 * the global derivatives follow exactly: J = diag(scale) J_phi A, H = A^T H_phi A. The global
 * Jacobian and Hessian patterns are assembled once, in nlp_finalize, from the local patterns;
 * evaluation then only gathers, calls the local function and scatters through precomputed maps.
 *
 * A whole NLP written as one expression graph is the special case of one block, one instance,
 * identity map (nlp_sx.h builds NlpFn from expression graphs).
 *
 * Ownership: nlp_add_block copies the function struct (not what ctx points to, which must outlive
 * the problem); nlp_add_instance copies the map. Everything is freed by nlp_free.
 * Infinity: bounds at or beyond +-NLP_INF (1e19, IPOPT's convention) mean "no bound". */
#ifndef HYPOLOAD_NLP_H
#define HYPOLOAD_NLP_H

#include <stddef.h>
#include <stdint.h>

#include "hypoload/sx.h"

#define NLP_INF 1e19

/* A local function with exact derivatives. Callbacks return 0 on success, > 0 for a
 * recoverable failure (NaN, out of domain: the solver backtracks), < 0 for a fatal one. */
typedef struct NlpFn {
  int n_in, n_out;
  int jac_nnz;           /* local Jacobian d out / d in, triplets */
  const int *jac_row;    /* size jac_nnz, output index */
  const int *jac_col;    /* size jac_nnz, input index */
  int hess_nnz;          /* lower triangle (row >= col) of Hessian of sum_i w_i out_i */
  const int *hess_row;   /* size hess_nnz */
  const int *hess_col;   /* size hess_nnz */
  int (*eval)(void *ctx, const double *in, double *out);                  /* out: n_out */
  int (*jac)(void *ctx, const double *in, double *jac_val);               /* jac_nnz values */
  int (*hess)(void *ctx, const double *in, const double *w, double *hess_val); /* may be NULL */
  void *ctx;
  const char *const *out_names; /* optional, size n_out, for messages */
} NlpFn;

enum { NLP_ROW_OBJ = -1, NLP_ROW_NONE = -2 };

/* Instance input map in compressed rows: input c takes b[c] + sum_{a=ptr[c]}^{ptr[c+1]-1}
 * coef[a] * z[var[a]]. b may be NULL (zeros); ptr NULL means every input is the constant b[c]. */
typedef struct {
  const double *b;   /* size n_in */
  const int *ptr;    /* size n_in+1 */
  const int *var;    /* size ptr[n_in] */
  const double *coef;/* size ptr[n_in] */
} NlpInMap;

/* Status codes: 0 converged, > 0 converged with a remark, < 0 failure. ORDER: one list. */
#define NLP_STATUS_LIST(X)                                                                  \
  X(NLP_CONVERGED, 0, "converged")                                                          \
  X(NLP_ACCEPTABLE, 1, "converged to the acceptable tolerance only")                        \
  X(NLP_FEASIBLE, 2, "feasible point found")                                                \
  X(NLP_STOPPED_XTOL, 3, "stopped: step below the x tolerance")                             \
  X(NLP_MAX_ITER, -1, "iteration limit reached")                                            \
  X(NLP_TIME_LIMIT, -2, "wall-time limit reached")                                          \
  X(NLP_CANCELLED, -3, "cancelled")                                                         \
  X(NLP_INFEASIBLE, -4, "infeasible")                                                       \
  X(NLP_RESTORATION_FAILED, -5, "restoration phase failed (probably infeasible)")           \
  X(NLP_SMALL_STEP, -6, "search direction became too small")                                \
  X(NLP_DIVERGING, -7, "iterates diverging (unbounded problem?)")                           \
  X(NLP_STEP_ERROR, -8, "error in step computation (singular KKT system?)")                 \
  X(NLP_EVAL_ERROR, -9, "invalid number in function or derivative evaluation")              \
  X(NLP_TOO_FEW_DOF, -10, "too few degrees of freedom (more equalities than variables)")    \
  X(NLP_INVALID, -11, "invalid problem or option")                                          \
  X(NLP_NOMEM, -12, "out of memory")                                                        \
  X(NLP_SOLVER_ERROR, -13, "solver failure")

#define NLP_STATUS_ENUM(name, code, msg) name = code,
typedef enum { NLP_STATUS_LIST(NLP_STATUS_ENUM) } NlpStatus;
#undef NLP_STATUS_ENUM
const char *nlp_status_name(int status);    /* "NLP_CONVERGED" */
const char *nlp_status_message(int status); /* "converged" */

typedef struct NlpProblem NlpProblem;

/* ---- building --------------------------------------------------------------------------- */
NlpProblem *nlp_new(int n, int m);        /* NULL on bad sizes or no memory */
NlpProblem *nlp_free(NlpProblem *P);      /* takes NULL, returns NULL */
int nlp_n(const NlpProblem *P);
int nlp_m(const NlpProblem *P);
/* Bounds default to (-inf, inf) for variables and [0, 0] for constraints. */
double *nlp_zl(NlpProblem *P);  /* size n, writable until solve */
double *nlp_zu(NlpProblem *P);
double *nlp_gl(NlpProblem *P);  /* size m */
double *nlp_gu(NlpProblem *P);
/* out_row: size fn->n_out, offsets from the instance's row0, or NLP_ROW_OBJ / NLP_ROW_NONE.
 * out_scale: size n_out or NULL (ones). name: block name for messages ("collocation").
 * Returns the block id (>= 0) or < 0 on error. */
int nlp_add_block(NlpProblem *P, const NlpFn *fn, const int *out_row, const double *out_scale,
                  const char *name);
/* Adds one use of a block; node is a label for messages (mesh interval, -1 for none).
 * weight multiplies the instance's objective outputs. Returns 0 or < 0 on error. */
int nlp_add_instance(NlpProblem *P, int block, int row0, double weight, const NlpInMap *map,
                     int node);
/* Changes the constant part of one instance's input c (data, parameters) after finalize. */
int nlp_set_instance_const(NlpProblem *P, int block, int instance, int c, double b);
/* Builds the global patterns and maps. err gets a message on failure. Returns 0 or < 0. */
int nlp_finalize(NlpProblem *P, HlError *err);
/* Optional names of variables and rows for messages (copied). */
int nlp_set_var_name(NlpProblem *P, int i, const char *name);

/* ---- evaluation (after finalize; what the backends call) -------------------------------- */
int nlp_jac_nnz(const NlpProblem *P);
int nlp_hess_nnz(const NlpProblem *P);
/* Patterns as triplets (C indexing); Hessian lower triangle. Valid until nlp_free. */
void nlp_jac_pattern(const NlpProblem *P, const int **row, const int **col);
void nlp_hess_pattern(const NlpProblem *P, const int **row, const int **col);
int nlp_has_hess(const NlpProblem *P);
int nlp_eval_f(NlpProblem *P, const double *z, double *f);
int nlp_eval_grad(NlpProblem *P, const double *z, double *grad);      /* size n, dense */
int nlp_eval_g(NlpProblem *P, const double *z, double *g);            /* size m */
int nlp_eval_jac(NlpProblem *P, const double *z, double *jac_val);    /* jac_nnz */
int nlp_eval_hess(NlpProblem *P, const double *z, double sigma, const double *lambda,
                  double *hess_val);                                   /* hess_nnz */
/* "block 'collocation' output 'q[2]' at node 7" or the variable's name; for messages. */
void nlp_describe_row(const NlpProblem *P, int row, char *buf, size_t len);
void nlp_describe_var(const NlpProblem *P, int i, char *buf, size_t len);
/* Seconds spent in nlp_eval_* since the last reset, and the number of calls. */
double nlp_eval_seconds(const NlpProblem *P);
double nlp_eval_cpu_seconds(const NlpProblem *P); /* process CPU time, same calls */
void nlp_eval_reset(NlpProblem *P);

/* ---- local functions and whole NLPs from expression graphs ------------------------------ */
/* NlpFn of the expressions out(in): in are distinct symbols of one graph. The function, its
 * sparse Jacobian and (want_hess) the lower triangle of its Lagrangian Hessian are compiled
 * once into tapes (sx.h); the patterns come from them. The graph may be freed afterwards.
 * out_names (may be NULL) name the outputs in messages. NULL on failure (err says why). */
typedef struct NlpSxFn NlpSxFn;
NlpSxFn *nlp_sxfn_new(const char *name, uint32_t n_in, const Sx *in, uint32_t n_out,
                      const Sx *out, int want_hess, const char *const *out_names, HlError *err);
NlpSxFn *nlp_sxfn_free(NlpSxFn *f); /* takes NULL, returns NULL */
const NlpFn *nlp_sxfn(const NlpSxFn *f);
/* Generates C for the function and its derivatives and loads it (sx_func_compile); returns 0,
 * or > 0 when the VM is kept (no compiler), < 0 on failure (the VM is kept too). */
int nlp_sxfn_compile(NlpSxFn *f, const SxCodegenOpts *opts, HlError *err);

/* The NLP  min f(x, p)  s.t.  gl <= g(x, p) <= gu,  xl <= x <= xu  as one block: x (nx) and p
 * (np) are distinct symbols, pval their values (NULL: zeros). Exact sparse gradient, Jacobian
 * and Lagrangian Hessian come from the expression graph; patterns are computed once. Bounds are
 * set afterwards through nlp_zl/zu/gl/gu. The problem owns the compiled functions. */
NlpProblem *nlp_from_sx(uint32_t nx, const Sx *x, uint32_t np, const Sx *p, const double *pval,
                        Sx f, uint32_t ng, const Sx *g, HlError *err);
/* Changes parameter j of a problem made by nlp_from_sx. */
int nlp_set_param(NlpProblem *P, int j, double value);
/* Hands an object to the problem, freed by nlp_free with fn(obj). */
int nlp_own(NlpProblem *P, void *obj, void (*fn)(void *));

/* ---- solving ---------------------------------------------------------------------------- */
typedef struct {
  int iter;
  double obj, inf_pr, inf_du, mu, elapsed_s;
  int restoration; /* 1 while in IPOPT's restoration phase */
} NlpProgress;

/* Progress sink, called once per iteration; return nonzero to cancel the solve. */
typedef int (*NlpProgressFn)(void *ud, const NlpProgress *p);
/* Formats "iter   12  obj  1.234568e-01  inf_pr 1.2e-06  inf_du 3.4e-05  t 1.23 s". */
void nlp_progress_format(const NlpProgress *p, char *buf, size_t len);

typedef struct {
  const char *key, *value; /* value as text; typed by the backend */
} NlpOption;

typedef struct {
  const NlpOption *options; /* passed through to the backend (IPOPT option names) */
  int n_options;
  double max_wall_s;        /* <= 0: none */
  NlpProgressFn progress;   /* may be NULL */
  void *progress_ud;
  const volatile int *cancel; /* may be NULL; nonzero stops at the next iteration */
} NlpSolveOptions;

typedef struct {
  int status;       /* NlpStatus */
  char message[512];/* status message with detail: "infeasible: constraint ... at node 7" */
  double obj;
  int iter;
  double wall_s, eval_s; /* wall time of the solve; part of it in function evaluation */
  double cpu_s, eval_cpu_s; /* the same as process CPU time (robust on a loaded machine) */
  double inf_pr;    /* max constraint/bound violation at the returned point */
  /* Arrays owned by the caller, each may be NULL: */
  double *z;        /* in: initial guess (size n, required); out: solution */
  double *g;        /* out: constraint values (m) */
  double *lambda;   /* out: constraint multipliers (m) */
  double *zl_mult, *zu_mult; /* out: bound multipliers (n) */
} NlpResult;

/* IPOPT (Ipopt 3.11 C interface, MUMPS). Options default to print_level 0 and no banner;
 * integer-valued options known to IPOPT are passed as integers, other numbers as reals.
 * If the problem has no Hessian, hessian_approximation limited-memory is set. */
int nlp_solve_ipopt(NlpProblem *P, const NlpSolveOptions *opt, NlpResult *res);

/* NLopt for small dense problems. algorithm: "slsqp" (equalities and inequalities, gradients),
 * "mma" (inequalities only, gradients), "bobyqa" (bounds only, derivative-free).
 * Options: xtol_rel, ftol_rel, ftol_abs, maxeval, maxtime, constraint_tol. */
int nlp_solve_nlopt(NlpProblem *P, const char *algorithm, const NlpSolveOptions *opt,
                    NlpResult *res);

/* ---- clocks (solve and build timing) ---------------------------------------------------- */
double nlp_now(void);     /* monotonic seconds */
double nlp_cpu_now(void); /* process CPU seconds */

#endif
