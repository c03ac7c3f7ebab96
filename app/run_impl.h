/* run_impl.h: helpers shared by the runner's files (a growable text buffer for JSON, a JSON
 * syntax check, file primitives: atomic writes, flat directories). */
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

/* ---- files (run_files.c) ---- */
/* Write all n bytes to fd (retrying on EINTR): 0 or -1. */
int run_write_all(int fd, const char *p, size_t n);
/* Write bytes to path atomically: path.tmp, fsync, rename, fsync of the directory. */
int run_write_atomic(const char *path, const char *data, size_t n);
/* fsync a directory by path (0 or -1). */
int run_fsync_dir(const char *dir);
/* Remove the flat directory name (relative to at, or AT_FDCWD) and its entries, never following
 * a symbolic link; 0 when it is gone. run_rm_flat_dir: the same by path, result ignored. */
int run_rm_flat_dir_at(int at, const char *name);
void run_rm_flat_dir(const char *dir);
/* fsync every file of a flat directory and the directory itself (0 or -1). */
int run_fsync_flat_dir(const char *dir);

/* Subject si's scaling in words (run_stage.c): the factors of each measurement and body, the
 * masses, the static pose's marker errors, the warnings; `hypoload check` prints it and each
 * scaling stage keeps it as scaling.txt. */
void run_scale_summary(const HlPlan *p, int si, const ScaleSubject *sub, RunBuf *b);

#endif
