/* sx.h: scalar expression graphs with algorithmic differentiation, sparsity and fast evaluation.
 *
 * The numeric spine of hypoload (issue 3). Model equations are written once on symbolic scalars
 * (Sx); a set of outputs is compiled into a function (SxFunc) with a flat instruction tape that
 * can be evaluated numerically (tape VM, or generated C loaded with dlopen), batched over many
 * points, called symbolically inside bigger graphs, and differentiated again into functions that
 * give exact sparse Jacobians and Lagrangian Hessians (lower triangle, CSC) for IPOPT.
 *
 * API CHANGE LOG (the API is stable once committed; it is only extended):
 *   v1 (first commit) — everything below. No change since.
 *
 * ---- Model ---------------------------------------------------------------------------------
 * SxGraph   owns the nodes of one expression DAG. Nodes are {op, a, b} referred to by uint32
 *           index; building an op hashes (op, a, b) so equal subexpressions are one node (CSE),
 *           constants are folded and trivial identities simplified (x+0, x*1, x*0, x-x, --x).
 * Sx        a value {graph, node id}: cheap to copy, no ownership. Its graph must outlive it.
 * SxFunc    a compiled function: named vector inputs (symbols) and named vector outputs. It owns a
 *           copy of everything it needs (tape, constants, names), so it outlives its graph, is
 *           read-only after creation (except sx_func_compile) and can be evaluated from many
 *           threads at once, each with its own workspace.
 *
 * ---- Errors --------------------------------------------------------------------------------
 * Building never aborts. If a node cannot be made (out of memory, operands from two graphs,
 * invalid Sx) the graph records a sticky error and the op returns an invalid Sx (id SX_NONE);
 * every op on an invalid Sx returns an invalid Sx, like NaN. Check sx_graph_status() once after
 * building, or let sx_func_new() report it. Functions that can fail return an int status
 * (0 ok, > 0 information, < 0 failure, names in HL_STATUS_LIST) or NULL, and fill an HlError with
 * a message when one is passed (err may be NULL).
 *
 * ---- Threads -------------------------------------------------------------------------------
 * One SxGraph must be built from one thread at a time. SxFunc evaluation is reentrant.
 *
 * Implementation status: everything declared here is implemented and tested
 * (tests/unit/test_sx*.c); docs/NUMERIC_CORE.md explains the design with a worked example. */
#ifndef HYPOLOAD_SX_H
#include "hypoload/error.h"
#define HYPOLOAD_SX_H

#include <stddef.h>
#include <stdint.h>

/* ============================================================================================
 * Status codes (one list: name, value, message)
 * ========================================================================================== */

/* ============================================================================================
 * Graph and scalar expressions
 * ========================================================================================== */
typedef struct SxGraph SxGraph;

#define SX_NONE UINT32_MAX /* id of an invalid expression */

typedef struct {
  SxGraph *g;  /* owning graph (NULL for an invalid expression) */
  uint32_t id; /* node index in g, SX_NONE if invalid */
} Sx;

SxGraph *sx_graph_new(void);             /* NULL when out of memory */
SxGraph *sx_graph_free(SxGraph *g);      /* takes NULL, returns NULL */
int sx_graph_status(const SxGraph *g);   /* 0, or the first (sticky) error status */
const char *sx_graph_error(const SxGraph *g); /* message of that error, "" if none */
uint32_t sx_graph_size(const SxGraph *g);     /* number of nodes */
size_t sx_graph_bytes(const SxGraph *g);      /* memory held by the graph, bytes */

/* Leaves. A symbol is an independent variable; its name is copied (used in messages and in
 * generated code comments). sx_sym_vec makes n symbols named name_0 .. name_{n-1}. */
Sx sx_sym(SxGraph *g, const char *name);
void sx_sym_vec(SxGraph *g, const char *name, uint32_t n, Sx *out /* size n */);
Sx sx_num(SxGraph *g, double v);      /* constant (hash-consed by its bits) */
Sx sx_c(Sx like, double v);           /* constant in the graph of `like` */

/* Queries on one expression. */
int sx_valid(Sx x);                   /* 1 if x is a node of a graph */
int sx_is_const(Sx x, double *value); /* 1 if x is a constant (value stored when non-NULL) */
int sx_is_sym(Sx x);                  /* 1 if x is a symbol */
const char *sx_sym_name(Sx x);        /* name of a symbol, NULL otherwise */
int sx_equal(Sx x, Sx y);             /* same node (structural equality thanks to hash-consing) */
/* Printed infix form for messages and debugging, truncated to n-1 chars; returns the full
 * length (as snprintf). Parts nested deeper than 24 levels print as @<node id>. */
size_t sx_print(Sx x, char *buf, size_t n);

/* Arithmetic. Operands must come from the same graph. */
Sx sx_add(Sx a, Sx b);
Sx sx_sub(Sx a, Sx b);
Sx sx_mul(Sx a, Sx b);
Sx sx_div(Sx a, Sx b);
Sx sx_neg(Sx a);
Sx sx_sq(Sx a);           /* a*a */
Sx sx_sqrt(Sx a);
Sx sx_pow(Sx a, Sx b);    /* a^b, variable exponent; C pow semantics for values */
Sx sx_powc(Sx a, double p); /* a^p, constant exponent (negative a fine for integer p) */
Sx sx_exp(Sx a);
Sx sx_log(Sx a);
Sx sx_sin(Sx a);
Sx sx_cos(Sx a);
Sx sx_tan(Sx a);
Sx sx_asin(Sx a);
Sx sx_acos(Sx a);
Sx sx_atan(Sx a);
Sx sx_atan2(Sx y, Sx x);
Sx sx_sinh(Sx a);
Sx sx_cosh(Sx a);
Sx sx_tanh(Sx a);
Sx sx_asinh(Sx a);
Sx sx_erf(Sx a);
Sx sx_fabs(Sx a);         /* derivative sign(a), 0 at 0 */
Sx sx_sign(Sx a);         /* -1, 0, 1; derivative 0 */
Sx sx_fmin(Sx a, Sx b);   /* derivative follows the smaller operand (a on ties) */
Sx sx_fmax(Sx a, Sx b);   /* derivative follows the larger operand (a on ties) */
/* Shorthands with a constant operand (readability in model code). */
Sx sx_addc(Sx a, double c); /* a + c */
Sx sx_mulc(Sx a, double c); /* a * c */
Sx sx_csub(double c, Sx a); /* c - a */
Sx sx_cdiv(double c, Sx a); /* c / a */

/* Comparisons give 1.0 or 0.0 (derivative zero); logic treats nonzero as true. */
Sx sx_lt(Sx a, Sx b);
Sx sx_le(Sx a, Sx b);
Sx sx_gt(Sx a, Sx b);
Sx sx_ge(Sx a, Sx b);
Sx sx_eq(Sx a, Sx b);
Sx sx_ne(Sx a, Sx b);
Sx sx_not(Sx a);
Sx sx_and(Sx a, Sx b);
Sx sx_or(Sx a, Sx b);
/* cond ? a : b with both branches evaluated (no short circuit; the graph stays a flat tape).
 * A NaN or inf in the branch not taken does not leak into the result: it is built from
 * if_else_zero(c, x) = c ? x : 0 nodes, never from c*a + (1-c)*b. Derivatives are
 * if_else(cond, da, db). */
Sx sx_if_else(Sx cond, Sx a, Sx b);
Sx sx_if_else_zero(Sx cond, Sx a); /* cond ? a : 0 */

/* Sums and dot products over arrays (balanced, so deep sums do not make deep graphs). */
Sx sx_sum(SxGraph *g, uint32_t n, const Sx *x);             /* 0 when n == 0 */
Sx sx_dot(SxGraph *g, uint32_t n, const Sx *x, const Sx *y);

/* ============================================================================================
 * 3-vectors, 3x3 rotations, spatial vectors (Featherstone notation: [angular; linear])
 * ========================================================================================== */
typedef struct { Sx x, y, z; } SxV3;
typedef struct { Sx m[3][3]; } SxM33;  /* row-major: m[row][col] */
typedef struct { SxV3 ang, lin; } SxSV; /* spatial motion or force vector */
/* Plücker transform from frame A to frame B: E rotates A-coordinates into B-coordinates
 * (v_B = E v_A), r is the position of B's origin expressed in A. */
typedef struct { SxM33 E; SxV3 r; } SxXf;

SxV3 sx_v3(Sx x, Sx y, Sx z);
SxV3 sx_v3_num(SxGraph *g, double x, double y, double z);
SxV3 sx_v3_zero(SxGraph *g);
SxV3 sx_v3_add(SxV3 a, SxV3 b);
SxV3 sx_v3_sub(SxV3 a, SxV3 b);
SxV3 sx_v3_neg(SxV3 a);
SxV3 sx_v3_scale(Sx s, SxV3 a);      /* s a */
SxV3 sx_v3_scalec(double s, SxV3 a); /* s a, constant s */
Sx sx_v3_dot(SxV3 a, SxV3 b);
SxV3 sx_v3_cross(SxV3 a, SxV3 b);
Sx sx_v3_norm(SxV3 a);               /* sqrt(a.a) */

SxM33 sx_m33_identity(SxGraph *g);
SxM33 sx_m33_num(SxGraph *g, const double m[9]); /* row-major */
SxM33 sx_m33_transpose(SxM33 a);
SxM33 sx_m33_mul(SxM33 a, SxM33 b);   /* a b */
SxM33 sx_m33_add(SxM33 a, SxM33 b);
SxV3 sx_m33_mulv(SxM33 a, SxV3 v);    /* a v */
SxV3 sx_m33_tmulv(SxM33 a, SxV3 v);   /* a^T v */
/* Rotation matrices R (v_parent = R v_child) about the x, y, z axes by angle q, and about a
 * unit axis given numerically (Rodrigues). */
SxM33 sx_m33_rotx(Sx q);
SxM33 sx_m33_roty(Sx q);
SxM33 sx_m33_rotz(Sx q);
SxM33 sx_m33_axis_angle(const double axis[3], Sx q); /* axis normalised internally */
SxM33 sx_m33_skew(SxV3 v);            /* [v]x, so skew(v) w = v x w */

SxSV sx_sv(SxV3 ang, SxV3 lin);
SxSV sx_sv_zero(SxGraph *g);
SxSV sx_sv_add(SxSV a, SxSV b);
SxSV sx_sv_sub(SxSV a, SxSV b);
SxSV sx_sv_scale(Sx s, SxSV a);
Sx sx_sv_dot(SxSV a, SxSV b);          /* a.ang.b.ang + a.lin.b.lin (motion . force = power) */
SxSV sx_sv_crossm(SxSV v, SxSV m);     /* v x m  (motion cross product) */
SxSV sx_sv_crossf(SxSV v, SxSV f);     /* v x* f (force cross product) */
SxXf sx_xf(SxM33 E, SxV3 r);
SxSV sx_xf_motion(SxXf X, SxSV m);     /* X m:      [E w; E (v - r x w)] */
SxSV sx_xf_force_t(SxXf X, SxSV f);    /* X^T f (B-force to A-force): [E^T n + r x E^T f; E^T f] */
SxXf sx_xf_compose(SxXf X2, SxXf X1);  /* X2 X1 (first X1: A->B, then X2: B->C) */

/* ============================================================================================
 * Symbolic transformations on expressions (results are nodes of the same graph)
 * ========================================================================================== */
/* Replace vars[k] (symbols) by vals[k] in ex[0..n_ex-1]; writes out[0..n_ex-1]. */
int sx_substitute(uint32_t n_ex, const Sx *ex, uint32_t n_v, const Sx *vars, const Sx *vals,
                  Sx *out);
/* Forward mode: df = (d f / d x) dx, one direction (dx[k] may be any expression). */
int sx_forward(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, const Sx *dx, Sx *df);
/* Reverse mode: xbar = (d f / d x)^T fbar. */
int sx_reverse(uint32_t nf, const Sx *f, const Sx *fbar, uint32_t nx, const Sx *x, Sx *xbar);
/* Gradient of a scalar: grad[k] = d f / d x[k]. */
int sx_gradient(Sx f, uint32_t nx, const Sx *x, Sx *grad);
/* 1 if expression e depends on symbol s structurally. */
int sx_depends(Sx e, Sx s);

/* ============================================================================================
 * Sparsity patterns (compressed column; rows sorted within each column)
 * ========================================================================================== */
typedef struct {
  uint32_t nrow, ncol;
  uint32_t nnz;
  uint32_t *colptr; /* size ncol+1 */
  uint32_t *row;    /* size nnz */
} SxCsc;

SxCsc *sx_csc_new(uint32_t nrow, uint32_t ncol, uint32_t nnz); /* colptr zeroed; NULL on OOM */
SxCsc *sx_csc_free(SxCsc *s);                                   /* takes NULL, returns NULL */
/* Triplets in CSC order (Ipopt's iRow/jCol), with index base 0 or 1. */
void sx_csc_triplets(const SxCsc *s, int base, int *irow /* nnz */, int *jcol /* nnz */);
/* Position of (i, j) in the value array, or -1 when structurally zero. */
long sx_csc_find(const SxCsc *s, uint32_t i, uint32_t j);

/* Jacobian pattern of f (nf) w.r.t. symbols x (nx), by dependency propagation (bitsets). */
SxCsc *sx_jac_sparsity(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, HlError *err);
/* Pattern of the Hessian of sum_k w_k f_k (any nonzero weights) w.r.t. x, full symmetric. */
SxCsc *sx_hess_sparsity(uint32_t nf, const Sx *f, uint32_t nx, const Sx *x, HlError *err);

/* ============================================================================================
 * Functions
 * ========================================================================================== */
typedef struct SxFunc SxFunc;

/* A named vector of expressions. For inputs every entry must be a distinct symbol. */
typedef struct {
  const char *name;
  uint32_t n;
  const Sx *x; /* size n; may be NULL when n == 0 */
} SxVec;

/* Compile outputs into a tape over the given inputs. Names are copied; the graph may be freed
 * afterwards. Fails (NULL, err filled) on graph errors, non-symbol or repeated inputs, and
 * outputs depending on symbols that are not inputs (the message names the output and symbol). */
SxFunc *sx_func_new(const char *name, int n_in, const SxVec *in, int n_out, const SxVec *out,
                    HlError *err);
SxFunc *sx_func_free(SxFunc *f); /* takes NULL, returns NULL */

const char *sx_func_name(const SxFunc *f);
int sx_func_n_in(const SxFunc *f);
int sx_func_n_out(const SxFunc *f);
uint32_t sx_func_in_size(const SxFunc *f, int i);
uint32_t sx_func_out_size(const SxFunc *f, int i);
const char *sx_func_in_name(const SxFunc *f, int i);
const char *sx_func_out_name(const SxFunc *f, int i);
int sx_func_in_index(const SxFunc *f, const char *name);  /* -1 if absent */
int sx_func_out_index(const SxFunc *f, const char *name); /* -1 if absent */
/* Outputs of derivative functions hold the nonzeros of a sparse matrix in CSC order; this gives
 * that pattern (owned by f), or NULL for a plain dense vector output. */
const SxCsc *sx_func_out_sparsity(const SxFunc *f, int i);
uint32_t sx_func_n_instr(const SxFunc *f); /* tape length (operations, not counting I/O) */
uint64_t sx_func_hash(const SxFunc *f);    /* hash of the tape (the code-cache key) */

/* ---- numeric evaluation ------------------------------------------------------------------ */
/* Workspace for one evaluation, in doubles. */
size_t sx_func_work(const SxFunc *f);
/* out[i][..] = f_i(in[0], ..., in[n_in-1]). in[i] == NULL reads zeros; out[i] == NULL skips
 * that output. w: sx_func_work(f) doubles. Uses generated code after a successful
 * sx_func_compile(), else the tape VM. Never allocates. */
void sx_func_eval(const SxFunc *f, const double *const *in, double *const *out, double *w);
void sx_func_eval_vm(const SxFunc *f, const double *const *in, double *const *out, double *w);

/* Batch: the same function at npts points. Point p reads in[i] + p*in_stride[i] and writes
 * out[i] + p*out_stride[i]. in_stride/out_stride NULL: each input/output's own size (points
 * stored one after the other); an in_stride entry 0 shares one value set across all points
 * (parameters). nthreads <= 1 runs in the caller's thread; more splits the points over
 * that many threads (started per call). w: nthreads * sx_func_work(f) doubles.
 * Returns 0, or HL_ERR_LIMIT (then every point was still evaluated, in the caller). */
int sx_func_eval_batch(const SxFunc *f, uint32_t npts, const double *const *in,
                       const size_t *in_stride, double *const *out, const size_t *out_stride,
                       int nthreads, double *w);

/* ---- symbolic use -------------------------------------------------------------------------- */
/* Call f on expressions of graph g (the tape is replayed into g, so the result is inlined and
 * shares nodes with g by hash-consing): in[i] has sx_func_in_size(f, i) entries, out[i] gets
 * sx_func_out_size(f, i). out[i] may be NULL to skip. */
int sx_func_call(const SxFunc *f, SxGraph *g, const Sx *const *in, Sx *const *out);

/* ---- derivative functions (each is again an SxFunc: differentiable and compilable) -------- */
/* Sparse Jacobian of output `out` w.r.t. input `in`. Inputs: the same as f. One output "jac"
 * with the nonzeros of the (out_size x in_size) Jacobian in CSC order; the pattern is
 * sx_func_out_sparsity(J, 0), exact (no structural zeros kept beyond dependency analysis).
 * Built by symbolic forward sweeps over a column colouring or reverse sweeps over a row
 * colouring, whichever builds the smaller graph. */
SxFunc *sx_func_jacobian(const SxFunc *f, int out, int in, HlError *err);
/* Lower triangle of the Hessian of the Lagrangian L = sum_k lam_k f_out,k w.r.t. input `in`.
 * Inputs: f's inputs followed by "lam" (size out_size(out)). One output "hess" with the
 * nonzeros of the lower triangle (row >= col) in CSC order, pattern as sx_func_out_sparsity.
 * Star colouring of the Hessian pattern; forward-over-reverse or reverse-over-reverse sweeps,
 * whichever builds the smaller graph. */
SxFunc *sx_func_hessian(const SxFunc *f, int out, int in, HlError *err);
/* Gradient of a scalar output w.r.t. input `in`: inputs as f, one dense output "grad". */
SxFunc *sx_func_gradient(const SxFunc *f, int out, int in, HlError *err);
/* Patterns only (cheaper than building the functions). Hessian pattern: lower triangle. */
SxCsc *sx_func_jac_sparsity(const SxFunc *f, int out, int in, HlError *err);
SxCsc *sx_func_hess_sparsity(const SxFunc *f, int out, int in, HlError *err);

/* ---- code generation ------------------------------------------------------------------------ */
typedef struct {
  const char *cache_dir; /* NULL: $XDG_CACHE_HOME/hypoload, else $HOME/.cache/hypoload */
  const char *cc;        /* NULL: $HYPOLOAD_CC, else "cc" */
  const char *cflags;    /* NULL: "-O2 -ffp-contract=off" (keeps VM and C bitwise close) */
} SxCodegenOpts;

/* Write C source for f: `void <symbol>(const double *const *in, double *const *out,
 * double *w)` with the same conventions as sx_func_eval (w: sx_func_work(f) doubles), plus
 * `<symbol>_batch` taking the arguments of sx_func_eval_batch without threads. */
int sx_func_write_c(const SxFunc *f, const char *symbol, const char *path, HlError *err);
/* Generate, compile (cc -shared -fPIC), load with dlopen, and make sx_func_eval use it. The
 * shared object is cached under cache_dir, keyed by sx_func_hash(f) (and the compiler flags),
 * so a second run loads it without compiling. Writing goes to a temporary file renamed into
 * place, so concurrent processes are safe. Returns 0 when loaded, HL_INFO_FALLBACK when no
 * compiler works (f keeps the VM), < 0 on other failures (f keeps the VM). */
int sx_func_compile(SxFunc *f, const SxCodegenOpts *opts, HlError *err);
int sx_func_is_compiled(const SxFunc *f);

#endif
