#!/bin/sh
# lang_fuzz_regressions.sh: inputs that the fuzzer once broke the interpreter with
# (tests/lang/fuzz_regressions/*.study) are now handled: `hypoload check` exits 0 (valid) or
# 1 (user error) within 20 s, with no sanitizer report, and every error it prints has a place.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
fail=0; n=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for f in tests/lang/fuzz_regressions/*.study; do
  [ -e "$f" ] || continue
  n=$((n + 1))
  timeout 20 "$HYPOLOAD" check "$f" >/dev/null 2>"$tmp/err"; rc=$?
  if [ $rc -ne 0 ] && [ $rc -ne 1 ]; then
    echo "FAIL: $f: exit $rc (expected 0 or 1; 124 = timeout)"; tail -n 15 "$tmp/err"; fail=1
  elif grep -q -e 'Sanitizer' -e 'runtime error:' "$tmp/err"; then
    echo "FAIL: $f: sanitizer report"; tail -n 15 "$tmp/err"; fail=1
  elif [ $rc -eq 1 ] && ! grep -qE '^[^ |].*:[0-9]+:[0-9]+: error: ' "$tmp/err"; then
    echo "FAIL: $f: exit 1 without a located error message"; tail -n 5 "$tmp/err"; fail=1
  else
    echo "ok: $f (exit $rc)"
  fi
done
echo "fuzz regressions: $n checked"
exit $fail
