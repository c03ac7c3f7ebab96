#!/bin/sh
# tests/run.sh: runs every unit-test binary given as argument and every tests/suites/*.sh,
# then prints one summary line. Environment: HYPOLOAD = the hypoload binary under test.
# A suite script prints its own detail and exits 0 when all its cases pass, 77 when some of them
# could not run (automake's convention; a SKIP: line in its log says what and why). A unit test
# skips with cmocka's skip(). Tests that need the OpenSim oracle data ($HYPOLOAD_ORACLE, default
# ../shared/oracle, beside the project) skip when they are absent; each skip is a SKIP line here
# and counted on the SUMMARY line. TEST_NO_SKIP=1 (for CI, which has the data) makes a skip fail.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(pwd)/tests/lsan.supp}"
: "${HYPOLOAD:=build/asan/hypoload}"
export HYPOLOAD
pass=0; fail=0; skip=0; failed=""; skipped=""
log=${TEST_LOGS:-build/test-logs}
mkdir -p "$log"
for t in "$@" tests/suites/*.sh; do
  [ -e "$t" ] || continue
  name=$(basename "$t")
  start=$(date +%s)
  if [ "${t%.sh}" != "$t" ]; then sh "$t" >"$log/$name.log" 2>&1; else "$t" >"$log/$name.log" 2>&1; fi
  rc=$?
  secs=$(( $(date +%s) - start ))
  why=""; note=""
  if [ $rc -eq 77 ]; then  # a suite that skipped some of its cases
    why=$(grep -m 3 '^SKIP:' "$log/$name.log" | sed 's/^SKIP: *//' | paste -sd ';' -)
    rc=0
  elif [ $rc -eq 0 ] && n=$(sed -n 's/^\[  SKIPPED \] \([0-9][0-9]*\) test(s).*/\1/p' "$log/$name.log") && [ -n "$n" ]; then
    # a unit test skipped for a reason says so on a SKIP: line (tests/unit/oracle_dir.h); a
    # skip without one is an opt-in test, run only when its variable is set (test_c3d's)
    of="$n of $(sed -n 's/^\[==========\] \([0-9][0-9]*\) test(s) run.*/\1/p' "$log/$name.log" | head -n 1) tests"
    if r=$(grep -m 1 '^SKIP:' "$log/$name.log"); then why="$of skipped: ${r#SKIP: }"
    else note=" ($of are opt-in and were not run)"; fi
  fi
  if [ $rc -eq 0 ] && [ -n "$why" ] && [ "${TEST_NO_SKIP:-0}" = 1 ]; then
    echo "    | TEST_NO_SKIP=1: a skip is a failure ($why)"; rc=77
  fi
  if [ $rc -eq 0 ] && [ -n "$why" ]; then
    skip=$((skip + 1)); skipped="$skipped $name"; printf 'SKIP %-40s %4ds (%s)\n' "$name" "$secs" "$why"
  elif [ $rc -eq 0 ]; then
    pass=$((pass + 1)); printf 'PASS %-40s %4ds%s\n' "$name" "$secs" "$note"
  else
    fail=$((fail + 1)); failed="$failed $name"; printf 'FAIL %-40s %4ds (exit %d)\n' "$name" "$secs" "$rc"
    tail -n 40 "$log/$name.log" | sed 's/^/    | /'
  fi
done
[ $skip -eq 0 ] || echo "skipped (their passing parts ran; the logs in $log say what was left out):$skipped"
if [ $fail -eq 0 ]; then
  echo "SUMMARY: $pass passed, 0 failed, $skip skipped"
else
  echo "SUMMARY: $pass passed, $fail failed, $skip skipped:$failed"
  exit 1
fi
