/* error.h: the one error value of hypoload, shared by every library module.
 *
 * A function that can fail returns an int status: HL_OK (0) on success, a negative HL_ERR_*
 * code on failure (positive values are information, never failure). When it has something to
 * say it fills an HlError the caller passes (which may be NULL: then only the code travels).
 * An error that points into a study or an input file carries its location; hl_error_format
 * prints such an error the way the language's own diagnostics do: "file:line:col: error: msg",
 * then the line quoted and a caret under the column.
 *
 * Library code never prints: it fills an HlError and returns its code. The application layer
 * (app/) formats it and maps the code to an exit status. */
#ifndef HYPOLOAD_ERROR_H
#define HYPOLOAD_ERROR_H

#include <stdarg.h>
#include <stddef.h>

/* ORDER: the codes, their names and their messages; the one list (SUNDIALS SUN_ERR_CODE_LIST). */
#define HL_STATUS_LIST(X)                                                                       \
  X(HL_OK, 0, "ok")                                                                             \
  X(HL_INFO_FALLBACK, 1, "no C compiler available; the tape VM is used instead")                \
  X(HL_ERR_NOMEM, -1, "out of memory")                                                          \
  X(HL_ERR_IO, -2, "cannot read or write a file")      /* open, read, write, rename, mkdir */   \
  X(HL_ERR_INPUT, -3, "invalid input")                 /* what the user wrote or supplied */    \
  X(HL_ERR_UNSUPPORTED, -4, "not supported")           /* valid, but not handled by hypoload */ \
  X(HL_ERR_REF, -5, "reference to an unknown name")    /* a body, coordinate, column, field */  \
  X(HL_ERR_NUMERIC, -6, "numerical failure")           /* NaN, singular matrix, no progress */  \
  X(HL_ERR_SOLVER, -7, "the solver did not converge")                                           \
  X(HL_ERR_LIMIT, -8, "a limit was reached")           /* size, time, iterations, depth */      \
  X(HL_ERR_INTERRUPTED, -9, "interrupted")                                                      \
  X(HL_ERR_INTERNAL, -10, "internal error")            /* a bug in hypoload */                  \
  X(HL_ERR_SYNTAX, -11, "malformed file")              /* XML, table or JSON syntax */          \
  X(HL_ERR_EVENTS, -12, "no usable gait events")       /* no cycle in the data */               \
  X(HL_ERR_TOOL, -13, "an external tool failed")       /* C compiler, plotting library */       \
  X(HL_ERR_DLOPEN, -14, "cannot load generated code")                                           \
  X(HL_ERR_GRAPH, -15, "invalid expression graph")     /* an op on an invalid Sx */

enum {
#define HL_STATUS_ENUM(name, value, msg) name = value,
  HL_STATUS_LIST(HL_STATUS_ENUM)
#undef HL_STATUS_ENUM
};

const char *hl_status_name(int code);    /* "HL_ERR_NOMEM"; "HL_UNKNOWN" for other codes */
const char *hl_status_message(int code); /* "out of memory" */

/* A place in a study or input file. file is borrowed (it must outlive the location's use). */
typedef struct {
  const char *file; /* path as given; NULL or "" when the error has no place */
  int line, col;    /* 1-based; line 0: no place in the file (col then ignored); col 0: none */
} HlLoc;

enum { HL_ERROR_FILE_MAX = 512, HL_ERROR_MSG_MAX = 1024 };

typedef struct {
  int code;                      /* HL_OK, or a negative HL_ERR_* code */
  char file[HL_ERROR_FILE_MAX];  /* location (copied): "" when none */
  int line, col;                 /* 1-based; 0 when unknown */
  char msg[HL_ERROR_MSG_MAX];    /* one line, no "file:line:col:" prefix, no "error: " */
} HlError;

/* Every setter accepts e == NULL (nothing is recorded) and returns code, so a failure reads
 * `return hl_error(e, HL_ERR_INPUT, "...", ...);`. */
int hl_error(HlError *e, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
int hl_verror(HlError *e, int code, const char *fmt, va_list ap);
/* Same, with a place in a file (loc.file NULL/"" or loc.line 0: no place). */
int hl_error_at(HlError *e, int code, HlLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Puts context in front of the message ("model 'x.osim': " + msg); keeps code and place.
 * Returns e->code (HL_OK for e == NULL). */
int hl_error_prefix(HlError *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Sets a place on an error that has none yet (a lower layer knew what, the caller knows where). */
void hl_error_locate(HlError *e, HlLoc loc);
void hl_error_clear(HlError *e);

/* The error as the user reads it, like the language's diagnostics:
 *   "file:line:col: error: msg\n    <the line>\n    ^\n"  (line quoted when the file can be read)
 *   "file: error: msg\n"                                    (file, no line)
 *   "error: msg\n"                                          (no place)
 * Writes at most n bytes including the NUL; returns the length it needed (like snprintf). */
size_t hl_error_format(const HlError *e, char *buf, size_t n);

/* The quoted source line and caret of the diagnostics, shared with the language's diag:
 * appends "    <line>\n    ^~~~\n" for the 1-based column col of line (len bytes, no newline),
 * underlining `width` characters (1 or more), to buf (size n, NUL-terminated, appended at its
 * current end). Long lines are cut around the column with "..."; control bytes and invalid
 * UTF-8 show as '?'. Returns the resulting string length. */
size_t hl_error_quote(char *buf, size_t n, const char *line, size_t len, int col, int width);
/* Same, the caret at byte offset off of line (the language's spans are byte offsets). */
size_t hl_error_quote_at(char *buf, size_t n, const char *line, size_t len, size_t off, int width);

#endif
