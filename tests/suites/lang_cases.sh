#!/bin/sh
# lang_cases.sh: the study-language case corpus (tests/lang/).
#
# tests/lang/errors/*.study    malformed or wrong studies. Each says what `hypoload check` must
#                              print, in comments:
#                                # expect: LINE:COL: error: MESSAGE      (a diagnostic in this file)
#                                # expect: PATH:LINE:COL: error: MESSAGE (one in another file)
#                                # exit: N
#                              The diagnostic header lines on stderr ("FILE:LINE:COL: level: ...")
#                              must be exactly the expected ones, in order; the quoted source lines
#                              and carets are not compared. `# expect-stderr: TEXT` additionally
#                              requires a whole stderr line (e.g. the "N errors" summary);
#                              `# args: --strict` passes options to check.
# tests/lang/errors/gen_*.sh   the same for inputs too big or too odd to commit (10 MB lines,
#                              deep nesting, NUL bytes, invalid UTF-8, empty file): the script
#                              writes the study on stdout; its own comments hold the expectations.
# tests/lang/<feature>/*.study valid studies: exit 0 (unless `# exit:` says otherwise), no
#                              diagnostics unless expected, and the output equal to the golden
#                              file beside it: NAME.out for `hypoload check` (the plan as text),
#                              NAME.json for `hypoload plan --json` (every value, to 17 digits).
# Every case must finish within $LANG_CASE_TIMEOUT seconds (default 20) without a sanitizer
# report. Environment: HYPOLOAD (binary). SHOW=1 prints what each failing case got;
# UPDATE=1 writes missing golden files of positive cases (.json unless a .out exists; review
# them before committing!).
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
: "${LANG_CASE_TIMEOUT:=20}"
pass=0; fail=0
jobs=${LANG_JOBS:-2}
top=$(mktemp -d)
trap 'rm -rf "$top"' EXIT
tmp=$top
list="$top/cases"

# run_check FILE [SPEC]: runs `hypoload check [ARGS] FILE`, ARGS from a `# args:` line of SPEC
# (default FILE), e.g. `# args: --strict`; sets rc, leaves stdout/stderr in $tmp/out, $tmp/err.
run_check() {
  args=$(sed -n 's/^# args: //p' "${2:-$1}" | head -n 1)
  # shellcheck disable=SC2086 # ARGS are words
  timeout "$LANG_CASE_TIMEOUT" "$HYPOLOAD" check $args "$1" >"$tmp/out" 2>"$tmp/err"
  rc=$?
}

# expectations SPECFILE STUDYPATH: the expected header lines, with STUDYPATH prepended to the
# ones that start with a line number.
expectations() {
  sed -n 's/^# expect: //p' "$1" | while IFS= read -r e; do
    case $e in
      [0-9]*) printf '%s:%s\n' "$2" "$e" ;;
      *) printf '%s\n' "$e" ;;
    esac
  done
}

# sanitizer_clean: no ASan/UBSan/LSan report and no crash exit.
sanitizer_clean() {
  ! grep -q -e 'ERROR: AddressSanitizer' -e 'ERROR: LeakSanitizer' -e 'runtime error:' \
            -e 'ERROR: UndefinedBehaviorSanitizer' "$tmp/err"
}

report_fail() { # case-name reason
  fail=$((fail + 1)); echo "FAIL: $1: $2"
  if [ "${SHOW:-0}" = 1 ] || [ "$fail" -le 3 ]; then
    sed 's/^/    | /' "$tmp/err" | head -n 12
  fi
}

# check_error_case SPECFILE STUDYPATH NAME
check_error_case() {
  spec=$1; study=$2; name=$3
  want_rc=$(sed -n 's/^# exit: *\([0-9]*\).*/\1/p' "$spec" | head -n 1)
  [ -n "$want_rc" ] || { report_fail "$name" "no '# exit:' line"; return; }
  expectations "$spec" "$study" >"$tmp/want"
  [ -s "$tmp/want" ] || [ "$want_rc" = 0 ] || { report_fail "$name" "no '# expect:' line"; return; }
  run_check "$study" "$spec"
  grep -E '^[^ |].*:[0-9]+:[0-9]+: (error|warning|note): ' "$tmp/err" >"$tmp/got" || true
  if [ "$rc" = 124 ]; then report_fail "$name" "timed out after ${LANG_CASE_TIMEOUT}s"; return; fi
  if ! sanitizer_clean; then report_fail "$name" "sanitizer report"; return; fi
  if [ "$rc" != "$want_rc" ]; then report_fail "$name" "exit $rc, expected $want_rc"; return; fi
  if ! cmp -s "$tmp/want" "$tmp/got"; then
    report_fail "$name" "diagnostics differ (< expected, > got)"
    diff "$tmp/want" "$tmp/got" | grep '^[<>]' | sed 's/^/    /' | head -n 10
    return
  fi
  missing=$(sed -n 's/^# expect-stderr: //p' "$spec" | while IFS= read -r l; do
    grep -qxF -- "$l" "$tmp/err" || printf '%s; ' "$l"; done)
  if [ -n "$missing" ]; then report_fail "$name" "stderr lacks: $missing"; return; fi
  pass=$((pass + 1))
}

# check_positive_case STUDY
check_positive_case() {
  f=$1; name=$f; out=${f%.study}.out; json=${f%.study}.json
  want_rc=$(sed -n 's/^# exit: *\([0-9]*\).*/\1/p' "$f" | head -n 1); want_rc=${want_rc:-0}
  run_check "$f"
  if [ "$rc" = 124 ]; then report_fail "$name" "timed out"; return; fi
  if ! sanitizer_clean; then report_fail "$name" "sanitizer report"; return; fi
  if [ "$rc" != "$want_rc" ]; then report_fail "$name" "exit $rc, expected $want_rc"; return; fi
  expectations "$f" "$f" >"$tmp/want"
  grep -E '^[^ |].*:[0-9]+:[0-9]+: (error|warning|note): ' "$tmp/err" >"$tmp/got" || true
  if ! cmp -s "$tmp/want" "$tmp/got"; then
    report_fail "$name" "diagnostics differ (< expected, > got)"
    diff "$tmp/want" "$tmp/got" | grep '^[<>]' | sed 's/^/    /' | head -n 10
    return
  fi
  if [ ! -e "$out" ] && [ ! -e "$json" ]; then
    if [ "${UPDATE:-0}" = 1 ]; then
      timeout "$LANG_CASE_TIMEOUT" "$HYPOLOAD" plan "$f" --json >"$json"; echo "wrote $json (review it)"
    else report_fail "$name" "no golden file ($out or $json)"; return; fi
  fi
  if [ -e "$out" ] && ! cmp -s "$out" "$tmp/out"; then
    report_fail "$name" "check output differs from $out (< expected, > got)"
    diff "$out" "$tmp/out" | sed 's/^/    /' | head -n 20
    return
  fi
  if [ -e "$json" ]; then
    timeout "$LANG_CASE_TIMEOUT" "$HYPOLOAD" plan "$f" --json >"$tmp/json" 2>"$tmp/err"
    if ! cmp -s "$json" "$tmp/json"; then
      report_fail "$name" "plan --json differs from $json (< expected, > got)"
      diff "$json" "$tmp/json" | sed 's/^/    /' | cut -c1-300 | head -n 20
      return
    fi
  fi
  pass=$((pass + 1))
}

# run_case LINE: one line of the case list ("error FILE", "gen SCRIPT", "ok FILE").
run_case() {
  kind=${1%% *}; f=${1#* }
  case $kind in
    error) check_error_case "$f" "$f" "$f" ;;
    gen)
      study="$tmp/$(basename "$f" .sh).study"
      if sh "$f" >"$study"; then check_error_case "$f" "$study" "$f"
      else report_fail "$f" "generator failed"; fi
      rm -f "$study" ;;
    ok) check_positive_case "$f" ;;
  esac
}

{
  for f in tests/lang/errors/*.study; do echo "error $f"; done
  for g in tests/lang/errors/gen_*.sh; do [ -e "$g" ] && echo "gen $g"; done
  for f in tests/lang/*/*.study; do
    case $f in tests/lang/errors/*|tests/lang/fuzz_regressions/*) continue ;; esac
    echo "ok $f"
  done
} >"$list"

# $LANG_JOBS workers (default 2), each over every LANG_JOBS-th case, with its own scratch
# directory and log; the logs are printed in worker order and the counts added up.
w=0
while [ $w -lt "$jobs" ]; do
  (
    tmp="$top/w$w"; mkdir -p "$tmp"; pass=0; fail=0
    awk -v w=$w -v n="$jobs" '(NR - 1) % n == w' "$list" | while IFS= read -r line; do
      run_case "$line"
      echo "$pass $fail" >"$tmp/counts"
    done
    [ -e "$tmp/counts" ] || echo "0 0" >"$tmp/counts"
  ) >"$top/log$w" 2>&1 &
  w=$((w + 1))
done
wait
w=0
while [ $w -lt "$jobs" ]; do
  cat "$top/log$w"
  read -r p f <"$top/w$w/counts"
  pass=$((pass + p)); fail=$((fail + f))
  w=$((w + 1))
done

echo "lang cases: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
