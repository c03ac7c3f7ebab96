/* cli_stdlib.h: where the command line looks for the stdlib when the study has none above it. */
#ifndef HYPOLOAD_CLI_STDLIB_H
#define HYPOLOAD_CLI_STDLIB_H

#include <stddef.h>

#include "hypoload/lang.h"

/* The stdlib this executable was installed with, for LangOptions.stdlib_fallback: the first
 * directory of EXE/../share/hypoload/stdlib (installed), EXE/../../stdlib (the source tree, for
 * build/rel/hypoload), PREFIX/share/hypoload/stdlib (compiled in); EXE is the running program
 * (/proc/self/exe). Writes it into buf and returns buf, or returns NULL when none exists. */
enum { CLI_STDLIB_PATH_MAX = 4096 }; /* a size for buf */
const char *cli_stdlib_fallback(char *buf, size_t n);
/* Every command's language options: all zero but stdlib_fallback, written into buf (size
 * CLI_STDLIB_PATH_MAX, which must outlive the options). */
LangOptions cli_lang_options(char buf[CLI_STDLIB_PATH_MAX]);

#endif
