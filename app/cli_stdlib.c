/* cli_stdlib.c: the stdlib found relative to the running executable or at its install prefix. */
#include "cli_stdlib.h"

#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The install prefix, compiled in by the Makefile (PREFIX). */
#ifndef HYPOLOAD_PREFIX
#define HYPOLOAD_PREFIX "/usr/local"
#endif

static int is_dir(const char *p) {
  struct stat st;
  return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

/* Writes "BASE/REL" into buf; returns buf when it fits and is a directory. */
static const char *try_dir(char *buf, size_t n, const char *base, const char *rel) {
  int w = snprintf(buf, n, "%s/%s", base, rel);
  return w > 0 && (size_t)w < n && is_dir(buf) ? buf : NULL;
}

const char *cli_stdlib_fallback(char *buf, size_t n) {
  char exe[PATH_MAX];
  ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (len > 0) {
    exe[len] = 0;
    char *slash = strrchr(exe, '/');
    if (slash) {
      *slash = 0; /* the executable's directory */
      if (try_dir(buf, n, exe, "../share/hypoload/stdlib")) return buf;
      if (try_dir(buf, n, exe, "../../stdlib")) return buf;
    }
  }
  return try_dir(buf, n, HYPOLOAD_PREFIX, "share/hypoload/stdlib");
}

LangOptions cli_lang_options(char buf[CLI_STDLIB_PATH_MAX]) {
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.stdlib_fallback = cli_stdlib_fallback(buf, CLI_STDLIB_PATH_MAX);
  return o;
}
