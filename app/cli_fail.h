/* cli_fail.h: a subcommand's one-line failure message, "hypoload CMD: message", on stderr. */
#ifndef HYPOLOAD_CLI_FAIL_H
#define HYPOLOAD_CLI_FAIL_H

/* Prints "hypoload <cmd>: " and the formatted message with a newline to stderr; returns rc (a
 * CLI_* exit code of cli.h), so a command fails with `return cli_fail("id", CLI_USER_ERROR, ...)`. */
int cli_fail(const char *cmd, int rc, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#endif
