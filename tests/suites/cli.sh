#!/bin/sh
# cli.sh: the command line's basic contract (version, help, exit codes).
set -u
fail=0
check() { # expected-exit description command...
  want=$1; shift; what=$1; shift
  "$@" >/dev/null 2>&1; got=$?
  if [ "$got" -ne "$want" ]; then echo "FAIL: $what: exit $got, expected $want"; fail=1; else echo "ok: $what"; fi
}
check 0 "--version" "$HYPOLOAD" --version
check 0 "help" "$HYPOLOAD" help
check 1 "unknown command" "$HYPOLOAD" frobnicate
check 1 "no command" "$HYPOLOAD"
"$HYPOLOAD" --version | grep -q '^hypoload [0-9]' || { echo "FAIL: version line"; fail=1; }
exit $fail
