#!/bin/sh
# run_cache.sh: `hypoload run` with the built-in echo executor (solves nothing, writes each job's
# description): the pool, the cache (a rerun solves nothing; a changed weight reruns only the jobs
# of its problem; a changed data file only its trial), --only, crash isolation, Ctrl-C and resume,
# and the default (tracking) executor's error on a file that is no model.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
export HYPOLOAD_STDLIB="$PWD/stdlib"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
ok() { echo "ok: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
check() { if eval "$1"; then ok "$2"; else fail "$2"; fi; }

cd "$tmp"
mkdir data models
echo '<OpenSimDocument/>' > models/m.osim
for g in 0.17 1; do for n in 1 2; do
  echo "motion $g $n" > data/hop_${g}g_$n.mot; echo "grf $g $n" > data/hop_${g}g_${n}_grf.mot
done; done
write_study() { # $1 = the weight W of problem moon's effort term
cat > w.study <<EOS
import "stdlib/protocols/cowburn2024" as paper
let W = $1
subject P01 {
  mass = 79.9 kg
  model = osim("models/m.osim")
}
problem moon extends paper.tracking {
  mesh = 10
  cost.effort = W * integral(sum(m in muscles: (volume_fraction(m) * activation(m))^2))
}
problem earth extends paper.tracking {
  mesh = 10
}
condition "0.17 g" {
  gravity = 1 g0
  problem = moon
  trials = motion_files("data/hop_0.17g_*.mot", grf = "data/hop_0.17g_*_grf.mot")
}
condition "1 g" {
  gravity = 1 g0
  problem = earth
  trials = motion_files("data/hop_1g_*.mot", grf = "data/hop_1g_*_grf.mot")
}
EOS
}
write_study 1
run() { "$HYPOLOAD" run w.study --plain "$@" >out.txt 2>err.txt; echo $? >rc.txt; }
solved() { grep -c '^\[[0-9]*/[0-9]*\] solved' out.txt; }
entries() { ls w.out/cache | grep -vc '^\.' ; }

# The default executor is the tracking solver: these files are no model, so every job is an
# error naming the file (exit 2), nothing is cached, and results.json lists the jobs as not run.
"$HYPOLOAD" run w.study --plain >out.txt 2>err.txt; rc=$?
check '[ $rc = 2 ] && grep -q "error .*models/m.osim:1: .*expected an <OpenSimDocument> holding a <Model>" out.txt &&
       [ "$(ls w.out/cache | grep -vc "^\.")" = 0 ] && grep -q "\"not_run\"" w.out/results.json' \
  "default executor (track): a bad model is an error naming the file, nothing cached, jobs not_run"
rm -rf w.out

run --executor=echo -j 2
check '[ "$(cat rc.txt)" = 0 ] && [ "$(solved)" = 8 ] && [ "$(entries)" = 8 ]' "first run: 8 jobs solved on 2 workers, 8 cache entries"
check 'grep -q "^8 jobs: 0 cached, 8 to run on 2 workers" out.txt' "first run announces 8 to run"
check 'grep -q "left ~" out.txt && grep -q "\[########################\] 8/8 jobs  100%" out.txt' "progress bar with time left"
check 'python3 -c "
import json,sys
m=json.load(open(\"w.out/manifest.json\"))
assert m[\"summary\"][\"solved\"]==8 and len(m[\"jobs\"])==8, m[\"summary\"]
assert m[\"ipopt_version\"] and m[\"hypoload_version\"] and len(m[\"inputs\"])==9
for j in m[\"jobs\"]:
    r=json.load(open(\"w.out/cache/%s/result.json\" % j[\"hash\"]))
    assert r[\"key\"]==j[\"key\"] and j[\"record\"][\"status\"]==\"solved\"
"' "manifest: 8 solved, versions, 9 input hashes; each entry's result is its own job's description"
check '[ -z "$(ls -a w.out/cache | grep "^\.tmp")" ]' "no temporary entries left"
cp w.out/manifest.json first.json

run --executor=echo -j 2
check '[ "$(cat rc.txt)" = 0 ] && [ "$(solved)" = 0 ] && grep -q "^8 jobs: 8 cached, 0 to run" out.txt' "unchanged rerun solves nothing"

write_study 2
run --executor=echo -j 2
check '[ "$(cat rc.txt)" = 0 ] && [ "$(solved)" = 4 ] && [ "$(grep "^\[[0-9]*/[0-9]*\] solved" out.txt | grep -vc "/moon/")" = 0 ]' \
  "changed weight of problem moon: exactly its 4 jobs rerun"
check '[ "$(entries)" = 12 ]' "the old moon entries stay (12 entries)"
write_study 1
run --executor=echo
check '[ "$(solved)" = 0 ]' "weight back to 1: all 8 found in the cache again"

echo "motion 1 2 changed" > data/hop_1g_2.mot
run --executor=echo
check '[ "$(solved)" = 2 ] && [ "$(grep solved out.txt | grep -c hop_1g_2/)" = 2 ]' "changed motion file: only its trial's 2 jobs rerun"

rm -rf w.out
run --executor=echo --only 'condition=0.17 g' --only guess=zero
check '[ "$(solved)" = 2 ] && [ "$(grep solved out.txt | grep -c "0.17 g/.*/zero")" = 2 ]' "--only condition=0.17 g --only guess=zero: 2 jobs"
run --executor=echo --only colour=red
check '[ "$(cat rc.txt)" = 1 ] && grep -q "unknown key .colour." err.txt' "--only with an unknown key: exit 1 and a message"
run --executor=echo --only trial=nope
check '[ "$(cat rc.txt)" = 1 ] && grep -q "no job matches" err.txt' "--only matching nothing: exit 1"

# Crash isolation: one job segfaults, the others finish and are cached.
rm -rf w.out
run --executor=echo:crash=hop_1g_1/earth/zero -j 2
check '[ "$(cat rc.txt)" = 2 ] && [ "$(solved)" = 7 ] && grep -E -q "crashed P01/1 g/hop_1g_1/earth/zero.*(signal 11|exited with status 1 without a result)" out.txt' \
  "a segfaulting job (SIGSEGV, or ASan's exit 1 in the sanitizer build): 7 others solved, the crash reported, exit 2"
check 'python3 -c "
import json
m=json.load(open(\"w.out/manifest.json\"))
st={j[\"key\"]:j[\"status\"] for j in m[\"jobs\"]}
assert st[\"P01/1 g/hop_1g_1/earth/zero\"]==\"crashed\" and m[\"summary\"][\"solved\"]==7, st
"' "manifest marks the crashed job"
check '[ "$(entries)" = 7 ] && [ -z "$(ls -a w.out/cache | grep "^\.tmp")" ]' "no entry and no temporary left by the crash"
run --executor=echo
check '[ "$(cat rc.txt)" = 0 ] && [ "$(solved)" = 1 ]' "rerun: only the crashed job runs"

# A failed (non-converged) job is cached and marked.
rm -rf w.out
run --executor=echo:fail=hop_0.17g_1/moon/zero
check '[ "$(cat rc.txt)" = 0 ] && grep -q "^\[[0-9]*/8\] failed  P01/0.17 g/hop_0.17g_1/moon/zero" out.txt && grep -q "^1 guess did not converge; its trial keeps a converged guess" out.txt' \
  "a failed guess is reported; its trial keeps the other (converged) guess, so exit 0"
run --executor=echo:fail=hop_0.17g_1/moon/zero
check '[ "$(solved)" = 0 ] && [ "$(cat rc.txt)" = 0 ] && grep -q "\"failed\": 1" w.out/manifest.json' "the failed job is cached and stays marked failed"
rm -rf w.out
run --executor=echo:fail=hop_0.17g_1/moon/
check '[ "$(cat rc.txt)" = 2 ] && grep -q "1 trial has no converged guess" err.txt && grep -q "\"failed\": 2" w.out/manifest.json' \
  "both guesses of a trial fail: exit 2, the trial named as unsolved"
run --executor=echo:fail=hop_0.17g_1/moon/ --only guess=zero
check '[ "$(cat rc.txt)" = 2 ]' "--only guess=zero, that guess failed: no converged guess of the trial in the run, exit 2"

# Ctrl-C: SIGINT while jobs of 0.4 s run; finished jobs are kept, a rerun resumes.
rm -rf w.out
"$HYPOLOAD" run w.study --plain --executor=echo:delay=0.4 -j 2 >out.txt 2>err.txt &
pid=$!
sleep 1.1
kill -INT $pid
wait $pid; rc=$?
n1=$(entries)
check '[ $rc = 1 ] && grep -q "interrupted; rerun" err.txt && [ "$n1" -ge 1 ] && [ "$n1" -lt 8 ]' \
  "SIGINT: exit 1, $n1 finished jobs kept"
check '[ -z "$(ls -a w.out/cache | grep "^\.tmp")" ] && grep -q "\"interrupted\": [1-9]" w.out/manifest.json' "no temporaries after SIGINT; manifest counts interrupted jobs"
for d in w.out/cache/*/; do python3 -c "import json,sys; json.load(open(sys.argv[1]+'job.json')); json.load(open(sys.argv[1]+'result.json'))" "$d" || fail "corrupt entry $d"; done
run --executor=echo -j 2
check '[ "$(cat rc.txt)" = 0 ] && [ "$(solved)" = $((8 - n1)) ]' "resume runs only the $((8 - n1)) unfinished jobs"

# A temporary left by a killed worker (pid that no longer exists) is swept, never read.
mkdir w.out/cache/.tmp-0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef-999999999 && echo junk > w.out/cache/.tmp-0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef-999999999/result.json
run --executor=echo
check '[ "$(solved)" = 0 ] && [ ! -d w.out/cache/.tmp-0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef-999999999 ]' "stale temporary of a dead worker removed"

# Bad options.
"$HYPOLOAD" run w.study -j 0 --executor=echo >out.txt 2>err.txt; rc=$?
check '[ $rc = 1 ] && grep -q "expected a number of workers" err.txt' "-j 0 rejected"
"$HYPOLOAD" run w.study --executor=solver9 >out.txt 2>err.txt; rc=$?
check '[ $rc = 1 ] && grep -q "unknown executor" err.txt' "unknown executor rejected"
"$HYPOLOAD" run w.study --mpi --executor=echo >out.txt 2>err.txt; rc=$?
check '[ $rc = 1 ] && grep -q "built without MPI" err.txt' "--mpi in the plain binary: clear error"
"$HYPOLOAD" run missing.study --executor=echo >out.txt 2>err.txt; rc=$?
check '[ $rc = 1 ]' "missing study: exit 1"

[ $fails = 0 ] || { echo "$fails failed"; exit 1; }
