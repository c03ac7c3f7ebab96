/* ocp.h: optimal control problems and their Radau direct-collocation transcription.
 *
 *   minimise    M(x(t0), x(tf), p, tf) + integral_{t0}^{tf} L(x, u, p, d(t), t) dt
 *   subject to  F(x, xdot, u, p, d(t), t) = 0          (implicit dynamics, nx residuals)
 *               or xdot = f(x, u, p, d(t), t)           (explicit dynamics)
 *               gl <= g(x, xdot, u, p, d(t), t) <= gu   (path constraints, at mesh points)
 *               el <= e(x(t0), x(tf), p, tf) <= eu      (boundary constraints)
 *               bounds on x (separately at t0 and tf), u, p, tf (fixed or free final time)
 *
 * x states, u controls (piecewise constant per mesh interval), p static parameters, d
 * time-varying data (references sampled at the collocation points). Every expression is built
 * on one SxGraph from the symbols the problem creates (ocp_sym): x, xdot, u, p, d, t for the
 * point functions and x0, xf, tf for the end-point functions.
 *
 * Transcription (docs/FORMULATION.md section 4): N mesh intervals of equal length h = (tf - t0)/N,
 * Legendre-Gauss-Radau points of degree d (1..5) per interval, state variables at every mesh
 * point and collocation point, controls per interval; collocation equations at the d points
 * (explicit: h f(X_kj, U_k) - sum_r C[r][j] X_kr = 0; implicit: F(X_kj, sum_r C[r][j] X_kr / h,
 * ...) = 0), continuity X_{k+1,0} - X_{k,d} = 0, path constraints at mesh points k = 0..N-1,
 * Lagrange cost by the Radau quadrature sum_j h B_j L_kj or, as in the paper's code, from the
 * mesh-point value h L_k (OCP_QUAD_MESH). Variable order: X_00, then per interval U_k, X_k1..X_kd,
 * X_{k+1,0}; then p, then tf when free. Row order per interval: path, collocation j = 1..d,
 * continuity; then the boundary constraints (the layout section at the end, OcpLayout, gives
 * every index).
 *
 * The point functions (collocation residual; path constraints with the mesh-point cost) are
 * compiled once as SxFuncs with their sparse Jacobian and Lagrangian Hessian, and used at every
 * point through the NLP layer's affine input maps (nlp.h): the global patterns are assembled from
 * the local ones, never densely.
 *
 * Scaling (on by default, off for benchmarks that must match an unscaled NLP): each variable is
 * z = s * z~ with s = max(|lb|, |ub|) from its finite bounds (1 when unbounded or zero) or a user
 * factor; collocation and continuity rows are divided by the state's factor, path and boundary
 * rows by user factors, the objective by a user factor. Results are always unscaled. */
#ifndef HYPOLOAD_OCP_H
#define HYPOLOAD_OCP_H

#include <stddef.h>

#include "hypoload/error.h"
#include "hypoload/nlp.h"
#include "hypoload/sx.h"

/* ---- Radau collocation coefficients (computed, not tabulated) ------------------------------ */
enum { OCP_MAX_DEGREE = 5 };
/* Legendre-Gauss-Radau points of degree d (1..OCP_MAX_DEGREE) on [0, 1] with tau[0] = 0 and
 * tau[d] = 1 (roots of P_d - P_{d-1} mapped from [-1, 1]); C[r*(d+1) + j] = l_r'(tau_j) (the
 * derivative of Lagrange basis r at point j), D[r] = l_r(1), B[r] = integral_0^1 l_r. Any of the
 * output pointers may be NULL. Returns HL_OK, or HL_ERR_INPUT for an unsupported degree. */
int ocp_radau(int d, double *tau, double *C, double *D, double *B);
/* Lagrange basis values l_r(s), r = 0..d, of the degree-d Radau points at s in [0, 1]. */
void ocp_radau_basis(int d, const double *tau, double s, double *l);

/* ---- problem definition -------------------------------------------------------------------- */
typedef struct OcpProblem OcpProblem;

typedef enum { OCP_QUAD_RADAU = 0, OCP_QUAD_MESH = 1 } OcpQuadrature;

/* Symbols of the problem, made by ocp_new on graph g (arrays owned by the problem). */
typedef struct {
  const Sx *x, *xdot, *u, *p, *d; /* nx, nx, nu, np, nd */
  Sx t;                           /* time at the point */
  const Sx *x0, *xf;              /* states at t0 and tf, for end-point functions */
  Sx tf;                          /* final time */
} OcpSyms;

/* g must outlive the problem until ocp_transcribe. names (may be NULL) label the states and
 * controls in messages and results ("q0", ...). NULL on bad sizes (HL_ERR_INPUT), no memory
 * (HL_ERR_NOMEM) or a failing graph (HL_ERR_GRAPH); err (may be NULL) says which. */
OcpProblem *ocp_new(SxGraph *g, int nx, int nu, int np, int nd, const char *const *x_names,
                    const char *const *u_names, HlError *err);
OcpProblem *ocp_free(OcpProblem *O); /* takes NULL, returns NULL */
const OcpSyms *ocp_sym(const OcpProblem *O);
int ocp_nx(const OcpProblem *O);
int ocp_nu(const OcpProblem *O);
int ocp_np(const OcpProblem *O);
int ocp_nd(const OcpProblem *O);

/* Each setter returns HL_OK or a negative HL_ERR_* code (HL_ERR_INPUT for a bad definition,
 * HL_ERR_NOMEM); the problem keeps the error (ocp_error, ocp_last_error), as do the functions
 * below. Expressions are copied by reference (the graph keeps them). */
int ocp_set_dynamics_explicit(OcpProblem *O, const Sx *f);  /* nx entries */
int ocp_set_dynamics_implicit(OcpProblem *O, const Sx *F);  /* nx entries */
/* Path constraints at the mesh points k = 0..N-1; scale (may be NULL) divides each row. */
int ocp_add_path(OcpProblem *O, int m, const Sx *g, const double *lb, const double *ub,
                 const double *scale, const char *name);
int ocp_set_lagrange(OcpProblem *O, Sx L, OcpQuadrature q);
int ocp_set_mayer(OcpProblem *O, Sx M);
int ocp_add_boundary(OcpProblem *O, int m, const Sx *e, const double *lb, const double *ub,
                     const char *name);
/* Time horizon: fixed [t0, tf], or free tf in [tf_lb, tf_ub] (tf used as the guess). */
int ocp_set_time(OcpProblem *O, double t0, double tf);
int ocp_set_free_time(OcpProblem *O, double t0, double tf_guess, double tf_lb, double tf_ub);
/* Bounds (NULL leaves a side unbounded). x bounds apply everywhere; x0/xf bounds replace them
 * at t0 and tf. */
int ocp_bound_x(OcpProblem *O, const double *lb, const double *ub);
int ocp_bound_x0(OcpProblem *O, const double *lb, const double *ub);
int ocp_bound_xf(OcpProblem *O, const double *lb, const double *ub);
int ocp_bound_u(OcpProblem *O, const double *lb, const double *ub);
int ocp_bound_p(OcpProblem *O, const double *lb, const double *ub);
/* Scaling: on (default 1); user factors override the bound-derived ones (NULL: keep). */
int ocp_set_scaling(OcpProblem *O, int on, const double *x_scale, const double *u_scale,
                    const double *p_scale, double obj_scale);
/* With scaling on: parameters with finite bounds use docs/FORMULATION.md 6.6's affine map onto
 * [-0.5, 0.5] (p = (ub - lb) p~ + (ub + lb)/2) instead of the multiplicative factor. */
int ocp_set_param_affine(OcpProblem *O, int on);
const char *ocp_error(const OcpProblem *O);          /* the last failure's message */
const HlError *ocp_last_error(const OcpProblem *O); /* the last failure (code and message) */

/* ---- transcription -------------------------------------------------------------------------- */
/* Builds the NLP for N intervals of degree d. After this, data and guesses refer to the grid. */
int ocp_transcribe(OcpProblem *O, int N, int d);
NlpProblem *ocp_nlp(OcpProblem *O);  /* owned by O */
int ocp_n_points(const OcpProblem *O); /* state points: N*d + 1 */
/* Time of state point i (i = k*d + j for j = 0..d-1, i = N*d for tf) at the current tf. */
double ocp_point_time(const OcpProblem *O, int i);
/* Time-varying data at state point i (nd values); the data of interval k's mesh point is that
 * of point k*d. */
int ocp_set_data(OcpProblem *O, int i, const double *d);
/* NLP variable index of control i of interval k (0 <= k < N), for per-interval bounds set
 * through nlp_zl/nlp_zu (scaled: value / control scale); -1 out of range. */
int ocp_control_index(const OcpProblem *O, int k, int i);
double ocp_control_scale(const OcpProblem *O, int i); /* its scale factor (1 unscaled; 0 before transcription) */
/* Generates C for the point functions and their derivatives and loads it (sx_func_compile);
 * 0 when compiled, > 0 when the tape VM is kept (no compiler), < 0 on failure. Seconds spent
 * are added to ocp_build_seconds. */
int ocp_codegen(OcpProblem *O, const SxCodegenOpts *opts);
/* Seconds spent in ocp_transcribe: building graphs, compiling functions and derivatives,
 * assembling the sparsity. */
double ocp_build_seconds(const OcpProblem *O);

/* ---- guesses --------------------------------------------------------------------------------- */
/* Trajectories at nt increasing times (row-major, nt x nx and nt x nu; either may be NULL),
 * interpolated linearly onto the state points (states) and interval starts (controls); what is
 * not given becomes 0 clipped into its bounds. p may be NULL. Writes the NLP variable vector
 * (scaled), size nlp_n. */
int ocp_guess(OcpProblem *O, int nt, const double *t, const double *x, const double *u,
              const double *p, double *z);

/* ---- solution -------------------------------------------------------------------------------- */
typedef struct {
  int N, d, nx, nu, np;
  double tau[OCP_MAX_DEGREE + 1];
  double t0, tf;
  double *t;       /* N*d+1 state-point times */
  double *x;       /* (N*d+1) x nx */
  double *u;       /* N x nu */
  double *p;       /* np */
  double *lam_dyn; /* (N*d) x nx multipliers of the collocation equations (unscaled) */
  double *lam_path;/* N x m_path (all path blocks in order) */
  int m_path;
  double obj;
  NlpResult nlp;   /* status, message, iterations, timing */
} OcpSolution;

/* Solves from the variable vector z (from ocp_guess; size nlp_n), with IPOPT. */
int ocp_solve(OcpProblem *O, const double *z, const NlpSolveOptions *opt, OcpSolution *sol);
void ocp_solution_free(OcpSolution *sol);
/* State at any time in [t0, tf] from the collocation polynomial of its interval; control
 * (piecewise constant, right-continuous; the last interval's at tf). */
void ocp_solution_x(const OcpSolution *sol, double t, double *x);
void ocp_solution_u(const OcpSolution *sol, double t, double *u);

/* Forward-simulates explicit dynamics with CVODES from the solution's initial state under its
 * interpolated controls (data interpolated along the collocation polynomial) and returns the
 * largest deviation max_i |x_sim,i - x_i| over the state points, or < 0 on failure. */
int ocp_verify_explicit(OcpProblem *O, const OcpSolution *sol, double *max_dev);
/* The same simulation restarted at every mesh point from the collocated state X_k0 (the local
 * error of the transcription between mesh points): dev[i] (nx) the largest |x_sim,i - x_i| of
 * state i over the collocation points, at[i] (nx) the state point (k*d + j) where it is. Returns
 * HL_OK or < 0 (explicit dynamics and a solution are needed). */
int ocp_verify_local(OcpProblem *O, const OcpSolution *sol, double *dev, int *at);

/* ---- variable and row layout of the transcription (ocp_layout.c) ------------------------------ */
/* Where ocp_transcribe puts each NLP variable and row. This is the one description of the
 * order: the transcription places every variable and row through these functions, and callers
 * that name variables or rows in diagnostics or set per-row bounds read the same layout from
 * ocp_layout_of (a transcribed problem) or ocp_layout_init (sizes alone). Variables: X_00, then
 * per interval k U_k, X_k1..X_kd, X_{k+1,0}; then p, then tf when free. Rows: per interval the
 * path blocks (m_path rows in the order ocp_add_path added them), collocation j = 1..d (nx each),
 * continuity (nx); then the boundary rows. */
typedef struct {
  int N, d, nx, nu, np, free_tf;
  int m_path;   /* path rows per interval (every block) */
  int var_per;  /* variables per interval: nu + (d + 1) nx */
  int row_per;  /* rows per interval: m_path + (d + 1) nx */
} OcpLayout;

typedef enum { OCP_VAR_X = 0, OCP_VAR_U = 1, OCP_VAR_P = 2, OCP_VAR_TF = 3 } OcpVarKind;
typedef enum { OCP_ROW_PATH = 0, OCP_ROW_COLLOCATION = 1, OCP_ROW_CONTINUITY = 2, OCP_ROW_BOUNDARY = 3 } OcpRowKind;

/* What a variable or row is: kind, interval k, point j and component i. A state X_{k,j} has
 * j = 0 at mesh point k (k = 0..N) and j = 1..d at the collocation points of interval k; a control
 * U_k has j = 0; a parameter is component i (k = j = 0). A path row is row i of interval k's path
 * rows; a collocation row is state i at point j = 1..d; a continuity row is state i between
 * interval k and k + 1; a boundary row is the i-th after every interval's rows (k = j = 0). */
typedef struct {
  int kind; /* OcpVarKind or OcpRowKind */
  int k, j, i;
} OcpPlace;

void ocp_layout_init(OcpLayout *L, int N, int d, int nx, int nu, int np, int free_tf, int m_path);
/* The layout of a transcribed problem (the one ocp_transcribe built its NLP with); HL_OK, or
 * HL_ERR_INPUT before ocp_transcribe (L untouched). */
int ocp_layout_of(const OcpProblem *O, OcpLayout *L);
int ocp_layout_n_vars(const OcpLayout *L);
/* rows of every interval (the boundary rows follow them) */
int ocp_layout_n_interval_rows(const OcpLayout *L);
/* First NLP variable (component 0) of state block X_{k,j} (j = 0: mesh point k = 0..N; j = 1..d:
 * collocation point j of interval k < N), of control block U_k, of the parameters; tf's index. */
int ocp_layout_x(const OcpLayout *L, int k, int j);
int ocp_layout_u(const OcpLayout *L, int k);
int ocp_layout_p(const OcpLayout *L);
int ocp_layout_tf(const OcpLayout *L);
/* NLP row of path row r of interval k; first row (state 0) of interval k's collocation point
 * j = 1..d and of its continuity rows; boundary row i */
int ocp_layout_path_row(const OcpLayout *L, int k, int r);
int ocp_layout_collocation_row(const OcpLayout *L, int k, int j);
int ocp_layout_continuity_row(const OcpLayout *L, int k);
int ocp_layout_boundary_row(const OcpLayout *L, int i);
/* Where variable z / row g sits; HL_OK, or HL_ERR_INPUT out of range (at untouched). */
int ocp_layout_var(const OcpLayout *L, int z, OcpPlace *at);
int ocp_layout_row(const OcpLayout *L, int g, int m_boundary, OcpPlace *at);

#endif
