/* plan_impl.h: what the files building the study plan share (plan_build.c, plan_value.c,
 * plan_trials.c); not part of the public API. */
#ifndef HYPOLOAD_PLAN_IMPL_H
#define HYPOLOAD_PLAN_IMPL_H

#include "eval_impl.h"

typedef struct {
  const void *key; /* a List or Rec of the evaluator */
  HlPVal val;      /* its conversion (items shared) */
} Memo;

typedef struct {  /* (kind, name) of a declared block -> its place among blocks of its kind */
  int kind;
  const char *name;
  uint32_t ordinal, decl;
} BlockIx;

typedef struct {
  Ev *ev;
  HlPlan *p;
  BlockIx *ix;   /* open addressing, size ix_cap (a power of two) */
  size_t ix_cap;
  long budget;   /* value nodes converted (guards against shared structure blown up) */
  bool ok;
  Memo *memo;    /* open addressing, size memo_cap: shared lists/records are converted once */
  size_t memo_cap, memo_n;
} Pb;

#define PLAN_MEMORY_LIMIT (512 << 20) /* interpreter and plan together */

/* Reports an error at sp and marks the build failed; returns false. */
bool pb_error(Pb *b, Span sp, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* The field key of r (its span through sp, may be NULL), or NULL. */
Value *pb_field(Rec *r, Ev *ev, const char *key, Span *sp);
/* "<kind> '<name>' needs a field '<key>' (<what>)"; returns false. */
bool pb_missing(Pb *b, Rec *r, const char *key, const char *what);
/* p relative to the main study file's directory, in the arena (NULL when out of memory). */
char *pb_path_rel(Pb *b, const char *p);
bool pb_file_exists(const char *p); /* a regular file */

/* Growable arrays in the arena: PUSH gives the next slot of arr (n used, cap allocated), or NULL
 * when out of memory (reported). */
#define PUSH(b, arr, n, cap, T)                                                  \
  ((n) < (cap) || pb_grow((b), (void **)&(arr), &(cap), sizeof(T), (n)) ? &(arr)[(n)++] : NULL)
bool pb_grow(Pb *b, void **arr, size_t *cap, size_t size, size_t n);

/* Plan value of v (plan_value.c); expressions allowed when allow_expr. */
bool pb_conv(Pb *b, Value v, HlPVal *out, int depth, bool allow_expr, Span sp);
bool pb_conv_rec(Pb *b, Rec *r, HlPVal *out, int depth, bool allow_expr);

/* Trials from a motion_files(...) value or a list of them, for condition cond (plan_trials.c). */
void pb_add_trials(Pb *b, Value *v, Span sp, int cond, size_t *cap);

#endif
