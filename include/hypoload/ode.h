/* ode.h: initial-value problems y' = f(t, y) on SUNDIALS CVODES, with event detection.
 *
 * A thin wrapper: BDF (stiff, Newton with a dense direct linear solver and the user's Jacobian
 * or CVODES' difference quotients) or Adams (non-stiff), scalar or vector absolute tolerances,
 * root functions g(t, y) whose sign changes stop the integration exactly at the event (CVODES
 * root finding), and dense output inside the last step. Messages CVODES would print go into the
 * solver's message buffer instead (library code does not print).
 *
 * Callbacks return 0 on success, > 0 for a recoverable failure (CVODES retries with a smaller
 * step), < 0 for a fatal one (the integration stops with ODE_RHS_FAIL). */
#ifndef HYPOLOAD_ODE_H
#define HYPOLOAD_ODE_H

#include <stddef.h>
#include <stdint.h>

#include "hypoload/sx.h"

typedef int (*OdeRhsFn)(double t, const double *y, double *ydot, void *ud);
/* Dense Jacobian d f / d y, column-major: J[j*n + i] = d f_i / d y_j (zeroed before the call). */
typedef int (*OdeJacFn)(double t, const double *y, double *J, void *ud);
typedef int (*OdeRootFn)(double t, const double *y, double *g, void *ud);
/* Sparse Jacobian values in the CSC order of OdeSpec's jac_colptr / jac_row. */
typedef int (*OdeSparseJacFn)(double t, const double *y, double *values, void *ud);

enum { ODE_BDF = 0, ODE_ADAMS = 1 };
enum { ODE_DENSE = 0, ODE_KLU = 1 }; /* Newton linear solver */

typedef struct {
  int n;                 /* number of states (>= 1) */
  OdeRhsFn rhs;          /* required */
  OdeJacFn jac;          /* NULL: difference quotients (BDF only) */
  void *ud;              /* passed to every callback */
  int n_roots;           /* number of root functions (0: none) */
  OdeRootFn roots;       /* g: n_roots values */
  const int *root_dir;   /* size n_roots: +1 rising only, -1 falling only, 0 both; NULL: both */
  int method;            /* ODE_BDF (default) or ODE_ADAMS */
  double rtol, atol;     /* 0: 1e-8 and 1e-10 */
  const double *atol_vec;/* size n, overrides atol when non-NULL */
  double max_step;       /* 0: unlimited */
  double init_step;      /* 0: CVODES' estimate */
  long max_steps;        /* 0: 100000 per ode_advance call */
  int linsol;            /* ODE_DENSE (default) or ODE_KLU (sparse LU, needs the fields below) */
  int jac_nnz;           /* ODE_KLU: nonzeros of d f / d y */
  const int *jac_colptr; /* size n+1 */
  const int *jac_row;    /* size jac_nnz, sorted within each column */
  OdeSparseJacFn jac_sparse;
} OdeSpec;

/* Status: 0 reached tout, 1 stopped at a root, < 0 failure. ORDER: one list. */
#define ODE_STATUS_LIST(X)                                              \
  X(ODE_OK, 0, "reached the output time")                               \
  X(ODE_ROOT, 1, "stopped at an event (root)")                          \
  X(ODE_BAD_INPUT, -1, "invalid input")                                 \
  X(ODE_NOMEM, -2, "out of memory")                                     \
  X(ODE_TOO_MUCH_WORK, -3, "too many steps before the output time")     \
  X(ODE_TOO_MUCH_ACC, -4, "tolerances too tight for machine precision") \
  X(ODE_CONV_FAIL, -5, "repeated error-test or convergence failures")   \
  X(ODE_RHS_FAIL, -6, "right-hand side failed")                         \
  X(ODE_FAIL, -7, "integration failed")

#define ODE_STATUS_ENUM(name, code, msg) name = code,
typedef enum { ODE_STATUS_LIST(ODE_STATUS_ENUM) } OdeStatus;
#undef ODE_STATUS_ENUM
const char *ode_status_message(int status);

typedef struct OdeSolver OdeSolver;

/* Copies spec (not what ud points to). NULL on failure with the reason in err. */
OdeSolver *ode_new(const OdeSpec *spec, double t0, const double *y0, HlError *err);
OdeSolver *ode_free(OdeSolver *s); /* takes NULL, returns NULL */
/* Integrates towards tout (either direction from the current time); *t and y (size n) get the
 * time reached and the state there. Returns ODE_OK, ODE_ROOT (then ode_roots tells which), or
 * < 0 with ode_message() saying why. Calling again after ODE_ROOT continues past the event. */
int ode_advance(OdeSolver *s, double tout, double *t, double *y);
/* After ODE_ROOT: flags[i] = +1 (g_i rose through 0), -1 (fell), 0 (no root). */
int ode_roots(OdeSolver *s, int *flags);
/* State at time t within the last step taken (dense output, CVODES' interpolant). */
int ode_dense(OdeSolver *s, double t, double *y);
/* Restarts from (t0, y0) with the same spec. */
int ode_reinit(OdeSolver *s, double t0, const double *y0);
const char *ode_message(const OdeSolver *s); /* last failure message, "" if none */
long ode_steps(const OdeSolver *s);          /* steps taken since creation or reinit */
long ode_rhs_evals(const OdeSolver *s);

/* ---- right-hand sides as expression graphs -------------------------------------------------
 * y' = f(t, y, p) with t a symbol, y n distinct symbols, p np parameter symbols (values in
 * ode_sx_params, zero initially) and optional root functions g(t, y, p). The right-hand side,
 * its exact sparse Jacobian d f / d y and the roots are compiled once; ode_sx_spec fills an
 * OdeSpec's n, rhs, jac (dense view), jac_nnz / jac_colptr / jac_row / jac_sparse (for ODE_KLU),
 * n_roots, roots and ud (the caller sets linsol, tolerances and the rest). The graph may be freed afterwards; the OdeSx must outlive the
 * solver built from the spec. */
typedef struct OdeSx OdeSx;
OdeSx *ode_sx_new(Sx t, uint32_t n, const Sx *y, const Sx *ydot, uint32_t np, const Sx *p,
                  uint32_t n_roots, const Sx *roots, HlError *err);
OdeSx *ode_sx_free(OdeSx *s); /* takes NULL, returns NULL */
void ode_sx_spec(OdeSx *s, OdeSpec *spec);
double *ode_sx_params(OdeSx *s); /* np values, writable */

#endif
