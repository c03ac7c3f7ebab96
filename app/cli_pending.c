/* cli_pending.c: weak placeholders for subcommands whose module has not landed yet.
 * A module's strong cli_<name> definition replaces the placeholder at link time. */
#include <stdio.h>

#include "cli.h"

#define CLI_PENDING(name, args, help)                                                   \
  __attribute__((weak)) int cli_##name(int argc, char **argv) {                         \
    (void)argc;                                                                          \
    fprintf(stderr, "hypoload %s: not yet available in this version\n", argv[0]);       \
    return CLI_USER_ERROR;                                                               \
  }
CLI_COMMANDS(CLI_PENDING)
