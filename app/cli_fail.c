/* cli_fail.c: a subcommand's one-line failure message on stderr (cli_fail.h). */
#include "cli_fail.h"

#include <stdarg.h>
#include <stdio.h>

int cli_fail(const char *cmd, int rc, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "hypoload %s: ", cmd);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  return rc;
}
