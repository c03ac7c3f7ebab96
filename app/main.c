/* main.c: the hypoload command line — dispatch to the subcommands of cli.h. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "hypoload/version.h"

typedef struct {
  const char *name, *args, *help;
  int (*fn)(int argc, char **argv);
} Command;

#define CLI_ENTRY(name, args, help) {#name, args, help, cli_##name},
static const Command commands[] = {CLI_COMMANDS(CLI_ENTRY)};
#undef CLI_ENTRY

static void usage(FILE *out) {
  fprintf(out, "hypoload %s - musculoskeletal loading in reduced gravity\n\n", HYPOLOAD_VERSION);
  fprintf(out, "usage: hypoload COMMAND [ARGS]\n\ncommands:\n");
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    fprintf(out, "  %-8s %-40s %s\n", commands[i].name, commands[i].args, commands[i].help);
  fprintf(out, "  %-8s %-40s %s\n", "help", "", "this text");
  fprintf(out, "\nexit codes: 0 ok, 1 user error, 2 solver failure, 3 internal error\n");
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return CLI_USER_ERROR;
  }
  const char *cmd = argv[1];
  if (!strcmp(cmd, "--version") || !strcmp(cmd, "version")) {
    printf("hypoload %s\n", HYPOLOAD_VERSION);
    return CLI_OK;
  }
  if (!strcmp(cmd, "help") || !strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
    usage(stdout);
    return CLI_OK;
  }
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    if (!strcmp(cmd, commands[i].name)) return commands[i].fn(argc - 1, argv + 1);
  fprintf(stderr, "hypoload: unknown command '%s' (try 'hypoload help')\n", cmd);
  return CLI_USER_ERROR;
}
