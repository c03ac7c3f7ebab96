/* sx_impl.h: internals shared by the files of the numeric core (graph nodes, tape, op table). */
#ifndef HYPOLOAD_SX_IMPL_H
#define HYPOLOAD_SX_IMPL_H

#include <math.h>
#include <stdint.h>

#include "hypoload/error.h"
#include "hypoload/arena.h"
#include "hypoload/sx.h"

/* The one op table (leaves CONST and SYM come first, outside it). Columns: name, arity, value expression of operands a and b (the VM, constant
 * folding and generated C all use it, so they agree bit for bit), then structural derivative
 * flags: d1a d1b (first partial w.r.t. a / b can be nonzero), d2aa d2ab d2bb (second partials),
 * and whether the op is commutative (operands sorted at build for better sharing).
 * The derivative rules themselves are in sx_ad.c (partials()), in the same order. ORDER SX_OP */
#define SX_OP_LIST(X)                                                                 \
  X(ADD, 2, a + b, 1, 1, 0, 0, 0, 1)                                                 \
  X(SUB, 2, a - b, 1, 1, 0, 0, 0, 0)                                                 \
  X(MUL, 2, a * b, 1, 1, 0, 1, 0, 1)                                                 \
  X(DIV, 2, a / b, 1, 1, 0, 1, 1, 0)                                                 \
  X(NEG, 1, -a, 1, 0, 0, 0, 0, 0)                                                    \
  X(SQ, 1, a * a, 1, 0, 1, 0, 0, 0)                                                  \
  X(SQRT, 1, sqrt(a), 1, 0, 1, 0, 0, 0)                                              \
  X(POW, 2, pow(a, b), 1, 1, 1, 1, 1, 0)                                             \
  X(EXP, 1, exp(a), 1, 0, 1, 0, 0, 0)                                                \
  X(LOG, 1, log(a), 1, 0, 1, 0, 0, 0)                                                \
  X(SIN, 1, sin(a), 1, 0, 1, 0, 0, 0)                                                \
  X(COS, 1, cos(a), 1, 0, 1, 0, 0, 0)                                                \
  X(TAN, 1, tan(a), 1, 0, 1, 0, 0, 0)                                                \
  X(ASIN, 1, asin(a), 1, 0, 1, 0, 0, 0)                                              \
  X(ACOS, 1, acos(a), 1, 0, 1, 0, 0, 0)                                              \
  X(ATAN, 1, atan(a), 1, 0, 1, 0, 0, 0)                                              \
  X(ATAN2, 2, atan2(a, b), 1, 1, 1, 1, 1, 0)                                         \
  X(SINH, 1, sinh(a), 1, 0, 1, 0, 0, 0)                                              \
  X(COSH, 1, cosh(a), 1, 0, 1, 0, 0, 0)                                              \
  X(TANH, 1, tanh(a), 1, 0, 1, 0, 0, 0)                                              \
  X(ASINH, 1, asinh(a), 1, 0, 1, 0, 0, 0)                                            \
  X(ERF, 1, erf(a), 1, 0, 1, 0, 0, 0)                                                \
  X(FABS, 1, fabs(a), 1, 0, 0, 0, 0, 0)                                              \
  X(SIGN, 1, (double)((a > 0) - (a < 0)), 0, 0, 0, 0, 0, 0)                          \
  X(FMIN, 2, fmin(a, b), 1, 1, 0, 0, 0, 1)                                           \
  X(FMAX, 2, fmax(a, b), 1, 1, 0, 0, 0, 1)                                           \
  X(LT, 2, (double)(a < b), 0, 0, 0, 0, 0, 0)                                        \
  X(LE, 2, (double)(a <= b), 0, 0, 0, 0, 0, 0)                                       \
  X(EQ, 2, (double)(a == b), 0, 0, 0, 0, 0, 1)                                       \
  X(NE, 2, (double)(a != b), 0, 0, 0, 0, 0, 1)                                       \
  X(NOT, 1, (double)(a == 0), 0, 0, 0, 0, 0, 0)                                      \
  X(AND, 2, (double)(a != 0 && b != 0), 0, 0, 0, 0, 0, 1)                            \
  X(OR, 2, (double)(a != 0 || b != 0), 0, 0, 0, 0, 0, 1)                             \
  X(IFZ, 2, (a != 0 ? b : 0.0), 0, 1, 0, 0, 0, 0)

enum {
  SX_OP_CONST, /* leaf: a, b hold the bits of the double */
  SX_OP_SYM,   /* leaf: a = b = symbol index */
#define SX_OP_ENUM(name, ar, ex, d1a, d1b, d2aa, d2ab, d2bb, comm) SX_OP_##name,
  SX_OP_LIST(SX_OP_ENUM)
#undef SX_OP_ENUM
  SX_OP_COUNT,
  /* tape-only instructions */
  SX_OP_INPUT = SX_OP_COUNT, /* w[res] = in[a][b] */
  SX_OP_OUTPUT,              /* out[res][b] = w[a] */
  /* fused multiply-add (two roundings, exactly the MUL then the ADD/SUB it replaces): a MUL
   * whose only use is an ADD or SUB is folded into it when the tape is compiled. The third
   * operand is the instruction's c field. */
  SX_OP_MULADD, /* w[res] = w[a]*w[b] + w[c] */
  SX_OP_MULSUB, /* w[res] = w[a]*w[b] - w[c] */
  SX_OP_SUBMUL, /* w[res] = w[c] - w[a]*w[b] */
  SX_OP_NTAPE
};

typedef struct {
  uint8_t arity;
  uint8_t d1a, d1b, d2aa, d2ab, d2bb, comm;
  const char *name;
} SxOpInfo;
extern const SxOpInfo sx_op_info[SX_OP_COUNT];

/* value of a non-leaf op, same expressions as the VM (used for constant folding) */
double sx_op_eval(int op, double a, double b);

/* ---- graph ----------------------------------------------------------------------------------- */
typedef struct {
  uint32_t op;
  uint32_t a, b; /* operand ids (b = a for unary ops); CONST: bits of the double; SYM: index */
} SxNode;

struct SxGraph {
  SxNode *node;   /* size cap */
  uint32_t n, cap;
  uint32_t *tab;  /* open-addressed hash table of node ids, SX_NONE = empty; size tabcap */
  uint32_t tabcap; /* power of two */
  char **symname; /* size symcap, strings in arena */
  uint32_t nsym, symcap;
  Arena arena;
  int status;     /* sticky: first error */
  char err[200];
};

Sx sx_node(SxGraph *g, uint32_t op, uint32_t a, uint32_t b); /* hash-consed, simplified */
void sx_graph_fail(SxGraph *g, int status, const char *msg);
static inline Sx sx_mk(SxGraph *g, uint32_t id) {
  Sx r = {id == SX_NONE ? NULL : g, id};
  return r;
}
static inline double sx_node_const(const SxNode *nd) {
  uint64_t u = ((uint64_t)nd->b << 32) | nd->a;
  double v;
  __builtin_memcpy(&v, &u, sizeof v);
  return v;
}

/* Post-order (topological) list of the nodes reachable from roots; no recursion.
 * *order is hl_malloc'ed (caller frees); returns the count or -1 on OOM. */
long sx_topo(const SxGraph *g, uint32_t nroots, const uint32_t *roots, uint32_t **order);

/* ---- tape ------------------------------------------------------------------------------------ */
typedef struct {
  uint32_t op : 8;  /* SX_OP_ */
  uint32_t c : 24;  /* third operand of the fused ops */
  uint32_t res;
  union {
    struct {
      uint32_t a, b;
    } i;
    double c; /* SX_OP_CONST */
  } u;
} SxInstr;

typedef void (*SxGenFn)(const double *const *in, double *const *out, double *w);

struct SxFunc {
  Arena arena;       /* everything below except the dl handle */
  char *name;
  int n_in, n_out;
  char **in_name, **out_name;   /* size n_in / n_out */
  uint32_t *in_size, *out_size;
  SxCsc **out_sp;               /* size n_out; NULL entries for dense outputs (freed with f) */
  char **in_elem_name;          /* symbol names per input element, flattened (codegen comments) */
  SxInstr *tape;                /* size ntape */
  uint32_t ntape, nw, nops;
  uint64_t hash, hash2;
  void *dl;
  SxGenFn gen;
};

static inline int sx_op_fused(uint32_t op) { return op >= SX_OP_MULADD && op <= SX_OP_SUBMUL; }

/* Close the shared object of generated code, if any (sx_codegen.c). */
void sx_codegen_unload(SxFunc *f);

/* Rebuild f's graph: fresh symbols for each input in a new graph, outputs by replaying the tape.
 * in_sx[i] / out_sx[i] are arena-allocated in ar. Returns the graph or NULL. */
SxGraph *sx_func_expand(const SxFunc *f, Arena *ar, Sx ***in_sx, Sx ***out_sx, HlError *err);

/* ---- sparsity on the tape ---------------------------------------------------------------- */
/* Jacobian pattern of output `out` w.r.t. input `in` (derivative-carrying dependencies only). */
SxCsc *sx_tape_jac_sparsity(const SxFunc *f, int out, int in, HlError *err);
/* Full symmetric Hessian pattern of sum_k lam_k f_out,k w.r.t. input `in`. */
SxCsc *sx_tape_hess_sparsity(const SxFunc *f, int out, int in, HlError *err);

/* Greedy colourings. Column colouring of a (nrow x ncol) pattern: columns sharing a row get
 * different colours. Star colouring of a symmetric pattern (every path on 4 vertices uses 3
 * colours, every edge 2). colour: size ncol; returns the number of colours, -1 on OOM. */
long sx_colour_columns(const SxCsc *s, uint32_t *colour);
long sx_colour_star(const SxCsc *s, uint32_t *colour);
SxCsc *sx_csc_transpose(const SxCsc *s);

#endif
