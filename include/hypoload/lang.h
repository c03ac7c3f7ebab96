/* lang.h: load a study file (or an in-memory buffer) and evaluate it into a study plan.
 *
 * The loader owns everything it allocates in one arena per study; lang_study_free releases it
 * all. Library code never prints: every diagnostic goes to the caller's sink, already rendered
 * as text ("file:line:col: error: message" + the quoted source line + a '^' underline).
 * A study with any error yields no plan (a run never starts on an invalid study). */
#ifndef HYPOLOAD_LANG_H
#define HYPOLOAD_LANG_H

#include <stddef.h>

#include "hypoload/plan.h"

typedef enum { LANG_DIAG_ERROR, LANG_DIAG_WARNING, LANG_DIAG_NOTE } LangDiagLevel;

typedef struct {
  LangDiagLevel level;
  const char *file;     /* path as given to the loader or written in the import; "" if none */
  int line;             /* 1-based; 0 when the diagnostic has no place (out of memory) */
  int col;              /* 1-based, in characters (UTF-8 code points) */
  const char *message;  /* one line, no "file:line:col:" prefix, no newline */
  const char *rendered; /* full text: header line, quoted source line, underline; ends in '\n' */
} LangDiag;

/* Called once per diagnostic, in source order within a phase; the strings live until the call
 * returns. */
typedef void (*LangDiagSink)(const LangDiag *d, void *ud);

enum {
  LANG_STRICT = 1u << 0,     /* run mode: data files referenced by trials/models must exist */
  LANG_NO_IMPORTS = 1u << 1, /* reject every import (fuzzing) */
};

typedef struct {
  unsigned flags;          /* LANG_STRICT | LANG_NO_IMPORTS */
  const char *stdlib_dir;  /* NULL: $HYPOLOAD_STDLIB, else the nearest stdlib/ above the file,
                              else stdlib_fallback, else ./stdlib */
  const char *stdlib_fallback; /* the caller's own candidate (the app passes the stdlib installed
                                  beside its executable or at its prefix); used when it is a
                                  directory; NULL: none */
  LangDiagSink sink;       /* NULL: diagnostics are counted but dropped */
  void *sink_ud;
  int max_errors;          /* 0: 20; after that one "too many errors" note and stop */
  long max_steps;          /* evaluation step budget; 0: 5,000,000 */
  int max_depth;           /* nesting limit for parsing and evaluation; 0: 200 */
} LangOptions;

typedef enum {
  LANG_OK = 0,      /* plan available */
  LANG_EUSER = 1,   /* the study has errors (reported through the sink) */
  LANG_ENOMEM = 3,  /* out of memory or internal failure (reported through the sink) */
} LangStatus;

typedef struct LangStudy LangStudy;

/* Load, evaluate and plan the study in file `path`. On LANG_OK *out holds the study; otherwise
 * *out is NULL and nothing is left allocated. opt may be NULL (defaults). */
LangStatus lang_load_file(const char *path, const LangOptions *opt, LangStudy **out);

/* Same from memory: `name` is used in diagnostics and as the base for relative imports;
 * bytes need not be NUL-terminated and may contain NUL bytes (they are errors). */
LangStatus lang_load_buffer(const char *name, const char *bytes, size_t len,
                            const LangOptions *opt, LangStudy **out);

const HlPlan *lang_study_plan(const LangStudy *s);
LangStudy *lang_study_free(LangStudy *s); /* takes NULL, returns NULL */


#endif
