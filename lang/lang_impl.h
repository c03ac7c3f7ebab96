/* lang_impl.h: types shared by the files of the interpreter (lexer, parser, evaluator, plan). */
#ifndef LANG_IMPL_H
#define LANG_IMPL_H

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hypoload/arena.h"
#include "hypoload/lang.h"
#include "hypoload/plan.h"
#include "keywords.h"
#include "units_table.h"

/* ---- source files and spans ------------------------------------------------------------ */
typedef struct {
  const char *path;  /* as given or as resolved for an import */
  const char *text;  /* size len, NUL-terminated copy */
  size_t len;
  uint32_t *lines;   /* byte offset of each line start, size nlines (built on demand) */
  size_t nlines;
  Arena *arena;      /* where lines is allocated */
} SrcFile;

typedef struct {
  const SrcFile *file;
  uint32_t start, end; /* byte offsets, end exclusive */
} Span;

/* ---- diagnostics (diag.c) -------------------------------------------------------------- */
typedef struct {
  Arena *arena;          /* scratch for rendering (the study arena) */
  LangDiagSink sink;
  void *ud;
  int nerrors;
  int max_errors;
  bool stopped;          /* max_errors reached */
  bool oom;              /* an allocation failed */
} Diag;

void diag_init(Diag *d, Arena *a, const LangOptions *opt);
/* Report an error at span (file may be NULL for errors with no place). Returns false. */
bool diag_error(Diag *d, Span sp, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
bool diag_verror(Diag *d, Span sp, const char *fmt, va_list ap);
/* Reports a warning at span: shown like an error, not counted (the study still loads). */
void diag_vwarning(Diag *d, Span sp, const char *fmt, va_list ap);
bool diag_oom(Diag *d);
void diag_loc(Span sp, int *line, int *col);
HlLoc diag_hlloc(Span sp);

/* ---- interned names --------------------------------------------------------------------- */
typedef struct Name Name;
struct Name {
  const char *s;
  uint32_t len, hash;
  int kw;          /* token type if a keyword, else 0 */
  int unit;        /* index+1 into the unit table, else 0 */
  Name *next;      /* hash chain */
};
typedef struct {
  Arena *arena;
  Name **buckets;
  size_t nbuckets, count;
} Interner;
bool intern_init(Interner *in, Arena *a);
Name *intern(Interner *in, const char *s, size_t len); /* NULL when out of memory */

/* ---- units (units.c) -------------------------------------------------------------------- */
typedef struct {
  const char *name;
  double factor;
  HlDim dim;
  int flags;
} UnitDef;
extern const UnitDef lang_units[];
extern const size_t lang_nunits;
int unit_lookup(const char *s, size_t len); /* index or -1 */

typedef struct {   /* a unit as written: N/cm^2 */
  const char *text;
  double factor;   /* SI value of one */
  HlDim dim;
  bool angle;
} UnitSpec;

bool dim_eq(HlDim a, HlDim b);
bool dim_zero(HlDim a);
HlDim dim_add(HlDim a, HlDim b, bool *overflow);
HlDim dim_sub(HlDim a, HlDim b, bool *overflow);
HlDim dim_scale(HlDim a, int k, bool *overflow);
HlDim dim_make(int m, int kg, int s);
/* "kg*m/s^2" style SI spelling, with N Pa J W for common dimensions ("" when dimensionless) */
const char *dim_si_text(HlDim d, char *buf, size_t n);
/* "length (m)", "force (N)", "a plain number" */
const char *dim_describe(HlDim d, char *buf, size_t n);

/* ---- tokens (lex.c) --------------------------------------------------------------------- */
typedef enum {
  TOK_EOF, TOK_NEWLINE, TOK_ERROR, TOK_NAME, TOK_NUMBER, TOK_STRING,
  TOK_LPAREN, TOK_RPAREN, TOK_LBRACKET, TOK_RBRACKET, TOK_LBRACE, TOK_RBRACE,
  TOK_COMMA, TOK_DOT, TOK_COLON, TOK_ASSIGN, TOK_ARROW,
  TOK_PLUS, TOK_MINUS, TOK_STAR, TOK_SLASH, TOK_CARET, TOK_PERCENT,
  TOK_EQ, TOK_NE, TOK_LT, TOK_LE, TOK_GT, TOK_GE,
#define TOK_KW_ENUM(id, text, cls) TOK_##id,
  LANG_KEYWORDS(TOK_KW_ENUM)
#undef TOK_KW_ENUM
  TOK_COUNT
} TokType;

typedef struct {
  TokType type;
  uint32_t start, end;   /* byte span */
  Name *name;            /* TOK_NAME and keywords */
  double num;            /* TOK_NUMBER */
  const char *msg;       /* TOK_ERROR: message */
} Token;

typedef struct {
  const SrcFile *file;
  Interner *in;
  uint32_t pos, end;
  uint8_t stack[256];    /* open brackets: '(' '[' '{' (deeper nesting counts as '(') */
  int depth;
  bool pending_nl;
  uint32_t nl_pos;       /* where the pending newline is (the '\n' ending the line) */
  Token last;            /* last token returned (for newline suppression) */
  Token pending;         /* a token to return next (the string after an error inside it) */
  bool has_pending;
  char errbuf[96];
  Arena *arena;
} Lexer;

void lex_init(Lexer *lx, const SrcFile *f, Interner *in, Arena *a, uint32_t start, uint32_t end);
Token lex_next(Lexer *lx);
const char *lex_tok_name(TokType t);  /* "'}'", "end of file", ... */

/* ---- syntax tree (parse.c) -------------------------------------------------------------- */
typedef enum {
  N_NUM, N_STR, N_STRPART, N_BOOL, N_NAME, N_LIST, N_RECORD, N_COMPREH, N_CALL, N_INDEX,
  N_FIELD, N_UNARY, N_BINARY, N_IF, N_LAMBDA, N_CONVERT, N_SUM,
  /* statements and block items */
  S_LET, S_FN, S_FOR, S_IF, S_IMPORT, S_BLOCK, S_FIELD, S_DIRECTIVE, S_EXPR
} NodeKind;

typedef struct Node Node;
/* ORDER: leaves (N_NUM N_BOOL N_NAME N_STRPART) are allocated only up to `a` (NODE_LEAF_SIZE),
 * so the fields they use come first and nothing reads a leaf's later fields. */
struct Node {
  NodeKind kind;
  int op;                /* N_UNARY/N_BINARY: TokType; S_BLOCK: HlBlockKind; S_DIRECTIVE: kind */
  Span span;             /* the whole construct */
  Span opspan;           /* the operator (errors at the operator) */
  Name *name;            /* bound / declared / field name */
  double num;
  const UnitSpec *unit;  /* N_NUM (optional) and N_CONVERT */
  const char *str;       /* N_STRPART, S_IMPORT path */
  size_t len;
  Node *a, *b, *c;       /* operands / condition / base / body parts (not in leaves) */
  Node **items;          /* lists, args, statements, fields */
  Name **names;          /* call arg names (NULL = positional), params, field path */
  uint32_t n, nnames;
};
#define NODE_LEAF_SIZE offsetof(Node, a)

typedef struct {
  Node **stmts;
  uint32_t n;
  bool foreign; /* PARSE_STOP_FOREIGN: the first statement failed, parsing stopped there */
} Ast;

/* Parse a whole file; errors go to d. Returns false only when out of memory. With
 * PARSE_STOP_FOREIGN (imports) a file whose first statement does not parse is taken for a
 * file of another kind (a data table, notes): parsing stops after that one error. */
enum { PARSE_STOP_FOREIGN = 1 };
bool parse_file(const SrcFile *f, Interner *in, Arena *a, Diag *d, int max_depth, int flags, Ast *out);

/* ---- study loading (load.c) ------------------------------------------------------------- */
bool src_read_file(Arena *a, const char *path, SrcFile **out, int *err);
SrcFile *src_from_buffer(Arena *a, const char *name, const char *bytes, size_t len);

#endif
