/* run_impl.h: helpers shared by the runner's files (a growable text buffer for JSON, a JSON
 * syntax check, atomic writes). */
#ifndef HYPOLOAD_RUN_IMPL_H
#define HYPOLOAD_RUN_IMPL_H

#include <stddef.h>

#include "hypoload/plan.h"
#include "hypoload/scale.h"

/* Paths and messages are cut to their buffers on purpose (snprintf), not by accident. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

typedef struct {
  char *s;      /* hl_realloc'd, NUL-terminated while !oom */
  size_t n, cap;
  int oom;      /* an append failed: the text is incomplete */
} RunBuf;

void runbuf_put(RunBuf *b, const char *s, size_t n);
void runbuf_puts(RunBuf *b, const char *s);
void runbuf_printf(RunBuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void runbuf_json_str(RunBuf *b, const char *s);   /* "..." escaped; null for NULL */
void runbuf_json_num(RunBuf *b, double x);        /* %.17g; null for NaN/inf */
void runbuf_free(RunBuf *b);

/* 1 when s[0..n) is exactly one well-formed JSON document (RFC 8259 syntax, nesting at most
 * 256 deep), else 0. run_json.c. */
int run_json_valid(const char *s, size_t n);

/* Write bytes to path atomically: path.tmp, fsync, rename, fsync of the directory. */
int run_write_atomic(const char *path, const char *data, size_t n);
/* Remove a flat directory (its files, then itself), never following a symbolic link. */
void run_rm_flat_dir(const char *dir);
/* fsync a directory by path (0 or -1). */
int run_fsync_dir(const char *dir);

/* Subject si's scaling in words (run_stage.c): the factors of each measurement and body, the
 * masses, the static pose's marker errors, the warnings; `hypoload check` prints it and each
 * scaling stage keeps it as scaling.txt. */
void run_scale_summary(const HlPlan *p, int si, const ScaleSubject *sub, RunBuf *b);

#endif
