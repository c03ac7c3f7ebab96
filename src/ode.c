/* ode.c: CVODES wrapper (BDF/Adams, dense Newton, root finding, dense output). */
#include "hypoload/ode.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include "hypoload/arena.h"

struct OdeSolver {
  OdeSpec spec;
  int *root_dir; /* copy, n_roots */
  int *colptr, *row; /* copies of the sparse Jacobian pattern (ODE_KLU) */
  SUNContext ctx;
  void *mem;
  N_Vector y;
  SUNMatrix A;
  SUNLinearSolver LS;
  int fatal; /* a callback returned < 0 */
  char msg[400];
};

#define ODE_STATUS_MSG(name, code, msg) case code: return msg;
const char *ode_status_message(int status) {
  switch (status) { ODE_STATUS_LIST(ODE_STATUS_MSG) }
  return "unknown status";
}
#undef ODE_STATUS_MSG

static int rhs_cb(realtype t, N_Vector y, N_Vector yd, void *ud) {
  OdeSolver *s = ud;
  int rc = s->spec.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yd), s->spec.ud);
  if (rc < 0) s->fatal = 1;
  if (rc == 0) {
    const double *d = N_VGetArrayPointer(yd);
    for (int i = 0; i < s->spec.n; i++)
      if (!isfinite(d[i])) return 1; /* recoverable: CVODES retries with a smaller step */
  }
  return rc;
}

static int jac_cb(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                  N_Vector t2, N_Vector t3) {
  OdeSolver *s = ud;
  double *Jd = SUNDenseMatrix_Data(J);
  int n = s->spec.n;
  memset(Jd, 0, sizeof(double) * (size_t)n * (size_t)n);
  int rc = s->spec.jac(t, N_VGetArrayPointer(y), Jd, s->spec.ud);
  if (rc < 0) s->fatal = 1;
  return rc;
}

/* KLU: the pattern is fixed, copied into the SUNDIALS matrix, values from the callback. */
static int jac_sparse_cb(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                         N_Vector t2, N_Vector t3) {
  OdeSolver *s = ud;
  sunindextype *cp = SUNSparseMatrix_IndexPointers(J), *ri = SUNSparseMatrix_IndexValues(J);
  for (int j = 0; j <= s->spec.n; j++) cp[j] = s->colptr[j];
  for (int e = 0; e < s->spec.jac_nnz; e++) ri[e] = s->row[e];
  int rc = s->spec.jac_sparse(t, N_VGetArrayPointer(y), SUNSparseMatrix_Data(J), s->spec.ud);
  if (rc < 0) s->fatal = 1;
  return rc;
}

static int root_cb(realtype t, N_Vector y, realtype *g, void *ud) {
  OdeSolver *s = ud;
  int rc = s->spec.roots(t, N_VGetArrayPointer(y), g, s->spec.ud);
  if (rc < 0) s->fatal = 1;
  return rc ? -1 : 0;
}

/* CVODES would print to stderr; keep the message instead. */
static void err_cb(int code, const char *module, const char *function, char *m, void *ud) {
  OdeSolver *s = ud;
  if (code >= 0) return; /* warnings are not failures */
  snprintf(s->msg, sizeof s->msg, "%s: %s", function ? function : "cvodes", m ? m : "");
}

static void release(OdeSolver *s) {
  if (s->mem) CVodeFree(&s->mem);
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  if (s->y) N_VDestroy(s->y);
  if (s->ctx) SUNContext_Free(&s->ctx);
  s->mem = NULL;
  s->LS = NULL;
  s->A = NULL;
  s->y = NULL;
}

OdeSolver *ode_free(OdeSolver *s) {
  if (!s) return NULL;
  release(s);
  hl_free(s->root_dir);
  hl_free(s->colptr);
  hl_free(s->row);
  hl_free(s);
  return NULL;
}

OdeSolver *ode_new(const OdeSpec *spec, double t0, const double *y0, HlError *err) {
  if (!spec || spec->n < 1 || !spec->rhs || !y0 || (spec->n_roots > 0 && !spec->roots) ||
      spec->n_roots < 0 || (spec->method != ODE_BDF && spec->method != ODE_ADAMS) ||
      spec->rtol < 0 || spec->atol < 0 || !isfinite(t0)) {
    hl_error(err, HL_ERR_INPUT,
             "ode: invalid problem (expected n >= 1, a right-hand side, an initial state, root "
             "functions when n_roots > 0, method BDF or Adams, tolerances >= 0)");
    return NULL;
  }
  if (spec->linsol == ODE_KLU) {
    int bad = !spec->jac_sparse || !spec->jac_colptr || spec->jac_nnz < 0 ||
              (spec->jac_nnz > 0 && !spec->jac_row) || spec->method != ODE_BDF;
    for (int j = 0; !bad && j < spec->n; j++)
      if (spec->jac_colptr[j] > spec->jac_colptr[j + 1]) bad = 1;
    if (!bad && (spec->jac_colptr[0] != 0 || spec->jac_colptr[spec->n] != spec->jac_nnz)) bad = 1;
    for (int e = 0; !bad && e < spec->jac_nnz; e++)
      if (spec->jac_row[e] < 0 || spec->jac_row[e] >= spec->n) bad = 1;
    if (bad) {
      hl_error(err, HL_ERR_INPUT,
               "ode: KLU needs BDF and a sparse Jacobian (callback, colptr[n+1] from "
               "0 to nnz, rows in 0..n-1)");
      return NULL;
    }
  } else if (spec->linsol != ODE_DENSE) {
    hl_error(err, HL_ERR_INPUT, "ode: unknown linear solver %d (expected ODE_DENSE or ODE_KLU)",
             spec->linsol);
    return NULL;
  }
  for (int i = 0; i < spec->n; i++)
    if (!isfinite(y0[i])) {
      hl_error(err, HL_ERR_INPUT, "ode: initial state y0[%d] is not finite", i);
      return NULL;
    }
  OdeSolver *s = hl_calloc(1, sizeof *s);
  if (!s) {
    hl_error(err, HL_ERR_NOMEM, "ode: out of memory");
    return NULL;
  }
  s->spec = *spec;
  if (s->spec.rtol == 0) s->spec.rtol = 1e-8;
  if (s->spec.atol == 0) s->spec.atol = 1e-10;
  if (s->spec.max_steps == 0) s->spec.max_steps = 100000;
  s->spec.atol_vec = NULL; /* not kept: copied into CVODES below */
  s->spec.jac_colptr = s->spec.jac_row = NULL; /* copied below */
  if (spec->n_roots > 0) {
    s->root_dir = hl_calloc((size_t)spec->n_roots, sizeof(int));
    if (!s->root_dir) goto oom;
    for (int i = 0; i < spec->n_roots; i++) s->root_dir[i] = spec->root_dir ? spec->root_dir[i] : 0;
  }
  if (SUNContext_Create(NULL, &s->ctx)) goto oom;
  s->y = N_VNew_Serial(spec->n, s->ctx);
  if (!s->y) goto oom;
  memcpy(N_VGetArrayPointer(s->y), y0, sizeof(double) * (size_t)spec->n);
  s->mem = CVodeCreate(spec->method == ODE_ADAMS ? CV_ADAMS : CV_BDF, s->ctx);
  if (!s->mem) goto oom;
  CVodeSetErrHandlerFn(s->mem, err_cb, s);
  if (CVodeInit(s->mem, rhs_cb, t0, s->y) != CV_SUCCESS) goto fail;
  CVodeSetUserData(s->mem, s);
  if (spec->atol_vec) {
    N_Vector av = N_VNew_Serial(spec->n, s->ctx);
    if (!av) goto oom;
    memcpy(N_VGetArrayPointer(av), spec->atol_vec, sizeof(double) * (size_t)spec->n);
    int rc = CVodeSVtolerances(s->mem, s->spec.rtol, av);
    N_VDestroy(av);
    if (rc != CV_SUCCESS) goto fail;
  } else if (CVodeSStolerances(s->mem, s->spec.rtol, s->spec.atol) != CV_SUCCESS) {
    goto fail;
  }
  if (spec->linsol == ODE_KLU) {
    int nnz = spec->jac_nnz > 0 ? spec->jac_nnz : 1;
    s->colptr = hl_malloc(sizeof(int) * ((size_t)spec->n + 1));
    s->row = hl_malloc(sizeof(int) * (size_t)nnz);
    if (!s->colptr || !s->row) goto oom;
    memcpy(s->colptr, spec->jac_colptr, sizeof(int) * ((size_t)spec->n + 1));
    if (spec->jac_nnz > 0) memcpy(s->row, spec->jac_row, sizeof(int) * (size_t)spec->jac_nnz);
    s->A = SUNSparseMatrix(spec->n, spec->n, nnz, CSC_MAT, s->ctx);
    s->LS = s->A ? SUNLinSol_KLU(s->y, s->A, s->ctx) : NULL;
    if (!s->A || !s->LS) goto oom;
    if (CVodeSetLinearSolver(s->mem, s->LS, s->A) != CV_SUCCESS) goto fail;
    if (CVodeSetJacFn(s->mem, jac_sparse_cb) != CV_SUCCESS) goto fail;
  } else {
    s->A = SUNDenseMatrix(spec->n, spec->n, s->ctx);
    s->LS = s->A ? SUNLinSol_Dense(s->y, s->A, s->ctx) : NULL;
    if (!s->A || !s->LS) goto oom;
    if (CVodeSetLinearSolver(s->mem, s->LS, s->A) != CV_SUCCESS) goto fail;
    if (spec->jac && CVodeSetJacFn(s->mem, jac_cb) != CV_SUCCESS) goto fail;
  }
  if (spec->n_roots > 0) {
    if (CVodeRootInit(s->mem, spec->n_roots, root_cb) != CV_SUCCESS) goto fail;
    CVodeSetRootDirection(s->mem, s->root_dir);
    CVodeSetNoInactiveRootWarn(s->mem);
  }
  CVodeSetMaxNumSteps(s->mem, s->spec.max_steps);
  if (spec->max_step > 0) CVodeSetMaxStep(s->mem, spec->max_step);
  if (spec->init_step > 0) CVodeSetInitStep(s->mem, spec->init_step);
  return s;
oom:
  hl_error(err, HL_ERR_NOMEM, "ode: out of memory creating the CVODES solver");
  return ode_free(s);
fail:
  hl_error(err, HL_ERR_SOLVER, "ode: CVODES setup failed: %s", s->msg);
  return ode_free(s);
}

int ode_reinit(OdeSolver *s, double t0, const double *y0) {
  memcpy(N_VGetArrayPointer(s->y), y0, sizeof(double) * (size_t)s->spec.n);
  s->fatal = 0;
  s->msg[0] = 0;
  return CVodeReInit(s->mem, t0, s->y) == CV_SUCCESS ? ODE_OK : ODE_BAD_INPUT;
}

int ode_advance(OdeSolver *s, double tout, double *t, double *y) {
  realtype tr = 0;
  s->msg[0] = 0;
  if (!isfinite(tout)) {
    snprintf(s->msg, sizeof s->msg, "ode: output time is not finite");
    return ODE_BAD_INPUT;
  }
  int rc = CVode(s->mem, tout, s->y, &tr, CV_NORMAL);
  *t = tr;
  memcpy(y, N_VGetArrayPointer(s->y), sizeof(double) * (size_t)s->spec.n);
  switch (rc) {
  case CV_SUCCESS:
  case CV_TSTOP_RETURN: return ODE_OK;
  case CV_ROOT_RETURN: return ODE_ROOT;
  case CV_TOO_MUCH_WORK: rc = ODE_TOO_MUCH_WORK; break;
  case CV_TOO_MUCH_ACC: rc = ODE_TOO_MUCH_ACC; break;
  case CV_ERR_FAILURE:
  case CV_CONV_FAILURE: rc = s->fatal ? ODE_RHS_FAIL : ODE_CONV_FAIL; break;
  case CV_RHSFUNC_FAIL:
  case CV_FIRST_RHSFUNC_ERR:
  case CV_REPTD_RHSFUNC_ERR:
  case CV_UNREC_RHSFUNC_ERR:
  case CV_RTFUNC_FAIL:
  case CV_LSETUP_FAIL:
  case CV_LSOLVE_FAIL: rc = ODE_RHS_FAIL; break;
  case CV_ILL_INPUT: rc = ODE_BAD_INPUT; break;
  default: rc = ODE_FAIL; break;
  }
  char cv[200];
  snprintf(cv, sizeof cv, "%.199s", s->msg);
  snprintf(s->msg, sizeof s->msg, "%s at t = %.9g%s%s", ode_status_message(rc), tr,
           cv[0] ? ": " : "", cv);
  return rc;
}

int ode_roots(OdeSolver *s, int *flags) {
  return CVodeGetRootInfo(s->mem, flags) == CV_SUCCESS ? 0 : -1;
}

int ode_dense(OdeSolver *s, double t, double *y) {
  N_Vector v = N_VMake_Serial(s->spec.n, y, s->ctx);
  if (!v) return ODE_NOMEM;
  int rc = CVodeGetDky(s->mem, t, 0, v);
  N_VDestroy(v);
  if (rc != CV_SUCCESS) {
    snprintf(s->msg, sizeof s->msg, "ode: time %.9g is outside the last step", t);
    return ODE_BAD_INPUT;
  }
  return ODE_OK;
}

const char *ode_message(const OdeSolver *s) { return s->msg; }

long ode_steps(const OdeSolver *s) {
  long n = 0;
  CVodeGetNumSteps(s->mem, &n);
  return n;
}

long ode_rhs_evals(const OdeSolver *s) {
  long n = 0;
  CVodeGetNumRhsEvals(s->mem, &n);
  return n;
}
