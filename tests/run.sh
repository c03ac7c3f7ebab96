#!/bin/sh
# tests/run.sh: runs every unit-test binary given as argument and every tests/suites/*.sh,
# then prints one summary line. Environment: HYPOLOAD = the hypoload binary under test.
# A suite script prints its own detail and exits 0 when all its cases pass.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(pwd)/tests/lsan.supp}"
: "${HYPOLOAD:=build/asan/hypoload}"
export HYPOLOAD
pass=0; fail=0; failed=""
log=${TEST_LOGS:-build/test-logs}
mkdir -p "$log"
for t in "$@" tests/suites/*.sh; do
  [ -e "$t" ] || continue
  name=$(basename "$t")
  start=$(date +%s)
  if [ "${t%.sh}" != "$t" ]; then sh "$t" >"$log/$name.log" 2>&1; else "$t" >"$log/$name.log" 2>&1; fi
  rc=$?
  secs=$(( $(date +%s) - start ))
  if [ $rc -eq 0 ]; then
    pass=$((pass + 1)); printf 'PASS %-40s %4ds\n' "$name" "$secs"
  else
    fail=$((fail + 1)); failed="$failed $name"; printf 'FAIL %-40s %4ds (exit %d)\n' "$name" "$secs" "$rc"
    tail -n 40 "$log/$name.log" | sed 's/^/    | /'
  fi
done
if [ $fail -eq 0 ]; then
  echo "SUMMARY: $pass passed, 0 failed"
else
  echo "SUMMARY: $pass passed, $fail failed:$failed"
  exit 1
fi
