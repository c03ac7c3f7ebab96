/* eval_impl.h: values, scopes and the evaluator state (eval.c, builtins.c, plan_build.c). */
#ifndef LANG_EVAL_IMPL_H
#define LANG_EVAL_IMPL_H

#include <limits.h>

#include "lang_impl.h"

typedef enum { V_NONE, V_NUM, V_BOOL, V_STR, V_LIST, V_REC, V_FN, V_BUILTIN, V_EXPR, V_SET } VKind;

typedef struct List List;
typedef struct Rec Rec;
typedef struct Closure Closure;
typedef struct Scope Scope;

typedef struct {
  uint8_t kind;          /* VKind */
  HlDim dim;             /* V_NUM */
  double num;            /* V_NUM: SI value; V_BOOL: 0/1; V_NONE: 1 = poisoned (error already reported) */
  union {
    const UnitSpec *du;  /* V_NUM: display unit or NULL (SI) */
    struct { const char *s; uint32_t len; } str;
    List *l;
    Rec *r;
    Closure *f;
    int bi;              /* V_BUILTIN: index in the builtin table */
    HlExpr *x;           /* V_EXPR */
    int set;             /* V_SET: HlSetKind */
  } u;
} Value;

struct List {
  uint32_t n;
  Value *v;
};

struct Rec {
  uint32_t n, cap;
  Name **keys;
  Value *vals;
  Span *spans;           /* where each field was set */
  int kind;              /* HlBlockKind, 0 for plain records */
  const char *tag;       /* type tag of helper records ("vertical_force") or NULL */
  const char *name;      /* block name */
  Span decl;             /* where the block/record was written */
  uint32_t *index;       /* hash index (slot -> field+1) when n is large */
  uint32_t index_cap, index_n;
};

struct Closure {
  const Node *def;       /* S_FN or N_LAMBDA: names/items = params/defaults, a = body */
  Scope *env;
  Name *name;            /* NULL for anonymous functions */
};

struct Scope {
  Scope *parent;
  Name **keys;           /* open addressing, size cap */
  uint32_t *slot;        /* keys[i] -> index into vals */
  Value *vals;           /* definition order, size n */
  Span *spans;
  Name **order;          /* names in definition order */
  uint32_t cap, n, vcap;
  Rec *fields;           /* block scopes: the block's fields so far, looked up first */
  bool captured;         /* a closure refers to this scope (or to one inside it): keep it */
  Scope *next_free;      /* free list of scopes for reuse */
};

typedef struct Module {
  char *path;            /* real path */
  Rec *exports;
  int state;             /* 1 loading, 2 done, 3 failed */
  struct Module *next;
} Module;

typedef struct {
  Rec *rec;
  Span span;
} Decl;

typedef struct Ev {
  Arena *a;
  Diag *d;
  Interner *in;
  unsigned flags;
  long steps, max_steps;
  int depth, max_depth;
  int calls;             /* closure calls in progress */
  Scope *free_scopes[5]; /* released scopes by capacity 2, 4, 8, 16, 32 */
  int in_problem;        /* > 0 while a problem block is evaluated: model quantities allowed */
  Scope *builtins;
  Module *modules;
  const char *stack[64]; /* import chain (paths) for cycle messages */
  int nstack;
  Decl *decls;           /* blocks of the main file, in order */
  uint32_t ndecls, capdecls;
  int collect;           /* > 0 while evaluating the main file's top level */
  Scope *module_scope;   /* the file being evaluated */
  const char *stdlib_dir;
  const char *main_dir;  /* directory of the main study file (data paths are relative to it) */
  int next_var;          /* symbolic sum variables */
  bool failed_step;      /* step budget exhausted (reported once) */
  Name *n_directives, *n_table, *n_figure, *n_prescription;
} Ev;

/* values and records (value.c) */
Value v_num(double x, HlDim d, const UnitSpec *du);
Value v_plain(double x);
Value v_bool(bool b);
Value v_str(const char *s, uint32_t len);
Value v_poison(void);
bool v_is_poison(Value v);
const char *v_kind_name(Value v); /* "a number", "a string", ... */
/* "record", "subject", ... by Rec kind (ORDER of the Rec kinds) */
extern const char *const v_block_words[];
/* describe v for messages: "force (N)", "a string", "a list" */
const char *v_describe(Value v, char *buf, size_t n);
/* text of v as str() gives it; NULL on out of memory */
char *v_to_text(Ev *ev, Value v, size_t *len);
bool v_equal(Value a, Value b);
/* shortest text of a number as the language prints it ("3", "0.25", "inf"; never "-0") */
void lang_fmt_num(double x, char *buf, size_t n);

/* growable text in hl_malloc memory (the caller frees p), failing once budget bytes are
 * exceeded or memory runs out (fail set, later puts ignored) */
typedef struct {
  char *p;
  size_t n, cap;
  bool fail;
  long budget;
} VText;
void v_text_put(VText *t, const char *s, size_t n);
void v_text_puts(VText *t, const char *s);

Rec *rec_new(Ev *ev, uint32_t cap);
Rec *rec_copy(Ev *ev, const Rec *r);
int rec_find(Rec *r, const Name *k);          /* index or -1 */
bool rec_put(Ev *ev, Rec *r, Name *k, Value v, Span sp); /* set or replace */
Value *rec_get(Rec *r, const Name *k);

/* scopes (scope.c) */
Scope *scope_new(Ev *ev, Scope *parent, uint32_t cap);
/* Give back a scope that nothing can refer to any more (not captured by a closure). */
void scope_release(Ev *ev, Scope *s);
void scope_capture(Scope *s); /* a closure now refers to s and its parents */
bool scope_define(Ev *ev, Scope *s, Name *k, Value v, Span sp);
Value *scope_lookup(Scope *s, const Name *k);

bool ev_error(Ev *ev, Span sp, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
bool ev_oom(Ev *ev);
bool ev_eval(Ev *ev, Scope *s, const Node *n, Value *out);
bool ev_call(Ev *ev, Value fn, const Value *args, uint32_t nargs, Span sp, Value *out);

/* symbolic expressions (builtins.c) */
HlExpr *sym_node(Ev *ev, HlExprOp op, HlDim dim, Span sp, uint32_t nargs);
HlExpr *sym_const(Ev *ev, double v, HlDim d, Span sp);
/* binary operators on numbers or expressions; op is a TokType */
bool ev_binary_sym(Ev *ev, int op, Value a, Value b, Span opspan, Value *out);

/* builtins (builtins.c) */
bool bi_install(Ev *ev, Scope *s);
bool bi_call(Ev *ev, int id, const Node *call, Value *args, Name **names, Span *spans, uint32_t n,
             Value *out);
const char *bi_name(int id);

/* plan (plan_build.c) */
bool plan_build(Ev *ev, const char *file, Scope *main_scope, HlPlan *out);

/* module loading (load.c) */
bool load_import(Ev *ev, const Node *imp, const SrcFile *from, Value *out);
bool eval_module(Ev *ev, const SrcFile *f, const Ast *ast, Scope *scope);

#endif
