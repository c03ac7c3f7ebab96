#!/bin/sh
# run_guard.sh: `hypoload run` (echo executor) against a hostile or damaged output folder and
# inputs: the sweep of temporaries never follows a link; FIFOs, devices, directories and huge
# files as inputs are refused by name; damaged cache entries are moved aside, reported and solved
# again; one run per folder; a foreign folder needs --force; SIGKILL of the whole process group
# at random points loses no finished entry.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
export HYPOLOAD_STDLIB="$PWD/stdlib"
tmp=$(mktemp -d)
[ -n "${KEEP:-}" ] || trap 'rm -rf "$tmp"' EXIT; echo "tmp $tmp"
fails=0
ok() { echo "ok: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
check() { if eval "$1"; then ok "$2"; else fail "$2"; fi; }

cd "$tmp"
mkdir data models
echo '<OpenSimDocument/>' > models/m.osim
echo '<OpenSimDocument/>' > loads.xml
for g in 0.17 1; do for n in 1 2; do
  echo "motion $g $n" > data/hop_${g}g_$n.mot; echo "grf $g $n" > data/hop_${g}g_${n}_grf.mot
done; done
cat > w.study <<EOS
import "stdlib/protocols/cowburn2024" as paper
subject P01 {
  mass = 79.9 kg
  model = osim("models/m.osim")
}
problem earth extends paper.tracking {
  mesh = 10
}
condition "0.17 g" {
  gravity = 1 g0
  problem = earth
  trials = motion_files("data/hop_0.17g_*.mot", grf = "data/hop_0.17g_*_grf.mot")
}
condition "1 g" {
  gravity = 1 g0
  problem = earth
  trials = motion_files("data/hop_1g_*.mot", grf = "data/hop_1g_*_grf.mot")
  external_loads = "loads.xml"
}
EOS
run() { "$HYPOLOAD" run w.study --plain --executor=echo "$@" >out.txt 2>err.txt; echo $? >rc.txt; }
rc() { cat rc.txt; }
solved() { grep -c '^\[[0-9]*/[0-9]*\] solved' out.txt; }
entries() { ls w.out/cache | grep -vc '^\.' ; }
valid_json() { python3 -c 'import json,sys; [json.load(open(f)) for f in sys.argv[1:]]' "$@" 2>/dev/null; }
hash_of() { grep -F "$1 " hashes.txt | cut -d' ' -f2; } # hashes.txt: "trial/problem/guess hash" of every job

run -j 2
check '[ "$(rc)" = 0 ] && [ "$(entries)" = 8 ] && [ -f w.out/.hypoload-folder ]' "first run: 8 entries, the folder marked as hypoload's"
python3 -c 'import json; [print(j["key"].split("/", 2)[2], j["hash"]) for j in json.load(open("w.out/manifest.json"))["jobs"]]' > hashes.txt

# 1. The sweep removes only stale temporaries named as hypoload names them, and never follows a
# link: links in the cache to folders outside --out leave their targets intact.
mkdir somewhere somewhere2
echo keep > somewhere/precious.txt; echo keep > somewhere2/precious.txt
H64=0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef
ln -s ../../somewhere w.out/cache/.tmp-x
ln -s ../../somewhere2 w.out/cache/.tmp-$H64-999999999
mkdir w.out/cache/.tmp-$H64-999999998 && echo junk > w.out/cache/.tmp-$H64-999999998/result.json
run
check '[ "$(rc)" = 0 ] && [ -f somewhere/precious.txt ] && [ -f somewhere2/precious.txt ]' \
  "links .tmp-x and .tmp-HASH-PID to folders outside --out: their targets are left intact"
check '[ ! -e w.out/cache/.tmp-$H64-999999998 ]' "a real stale temporary (dead pid) is swept"
rm -f w.out/cache/.tmp-x w.out/cache/.tmp-$H64-999999999

# 2. Inputs that are no bounded regular file are refused by name, before anything runs.
mv loads.xml loads.keep
mkfifo loads.xml
timeout 20 "$HYPOLOAD" run w.study --executor=echo >out.txt 2>err.txt; r=$?
check '[ $r = 1 ] && grep -q "loads.xml: is a FIFO (named pipe), not a regular file" err.txt' "external_loads naming a FIFO: exit 1, 'is a FIFO' (no hang)"
rm loads.xml; ln -s /dev/zero loads.xml
timeout 20 "$HYPOLOAD" run w.study --executor=echo >out.txt 2>err.txt; r=$?
check '[ $r = 1 ] && grep -q "loads.xml: is a character device, not a regular file" err.txt' "external_loads naming a device: exit 1, 'is a device'"
rm loads.xml; mkdir loads.xml
timeout 20 "$HYPOLOAD" run w.study --executor=echo >out.txt 2>err.txt; r=$?
check '[ $r = 1 ] && grep -q "loads.xml: is a directory" err.txt' "external_loads naming a directory: exit 1, 'is a directory'"
rmdir loads.xml; truncate -s 2G loads.xml
timeout 20 "$HYPOLOAD" run w.study --executor=echo >out.txt 2>err.txt; r=$?
check '[ $r = 1 ] && grep -q "loads.xml: larger than the 1024 MiB limit" err.txt' "a 2 GB external_loads: exit 1, too large"
rm loads.xml; mv loads.keep loads.xml

# 3. Damaged entries: each is reported, moved aside and solved again; the manifest stays JSON.
damage() { # $1 = job key suffix, $2 = what to do to its entry directory $d
  d=w.out/cache/$(hash_of "$1"); eval "$2"
}
damage hop_0.17g_1/earth/zero ': > $d/job.json'
damage hop_0.17g_1/earth/data_informed 'rm $d/result.json'
damage hop_0.17g_2/earth/zero 'head -c 40 $d/result.json > $d/t && mv $d/t $d/result.json'
damage hop_0.17g_2/earth/data_informed 'python3 -c "import sys; p=sys.argv[1]; b=bytearray(open(p,\"rb\").read()); b[30]^=1; open(p,\"wb\").write(b)" $d/result.json'
damage hop_1g_1/earth/zero 'sed -i "s/hop_1g_1/hop_1g_9/" $d/result.json'
damage hop_1g_1/earth/data_informed 'grep -v result_sha256 $d/job.json | sed "s/\"elapsed_s\": \([0-9.]*\),/\"elapsed_s\": \1/" > $d/t && mv $d/t $d/job.json'
run -j 2
check '[ "$(rc)" = 0 ] && [ "$(solved)" = 6 ] && grep -q "^8 jobs: 2 cached, 6 to run" out.txt' \
  "six damaged entries (emptied job.json, deleted/truncated/bit-flipped/edited result, no checksum): all 6 solved again"
check '[ "$(grep -c "damaged cache entry" err.txt)" = 6 ] && grep -q "hop_0.17g_1/earth/zero.*job.json is not valid JSON" err.txt &&
       grep -q "hop_1g_1/earth/zero.*do not match" err.txt && grep -q "hop_1g_1/earth/data_informed.*no result checksum" err.txt' \
  "each damaged entry is reported with its reason"
check '[ "$(ls -a w.out/cache | grep -c "^\.damaged-")" = 6 ] && [ "$(entries)" = 8 ]' "the damaged entries are kept aside as cache/.damaged-*; 8 good entries"
check 'valid_json w.out/manifest.json w.out/cache/*/job.json w.out/cache/*/result.json && grep -q "\"solved\": 8" w.out/manifest.json' \
  "manifest and every entry parse; 8 solved"
run
check '[ "$(rc)" = 0 ] && [ "$(solved)" = 0 ] && [ ! -s err.txt ]' "the next run finds all 8 healed entries, nothing reported"

# A damaged entry that appears at a job's place while it runs is not ignored (ENOTEMPTY): it is
# moved aside and the new result takes its place.
h=$(hash_of hop_1g_2/earth/zero)
rm -rf w.out/cache/$h
"$HYPOLOAD" run w.study --plain --executor=echo:delay=1 >out.txt 2>err.txt &
pid=$!
sleep 0.5
mkdir w.out/cache/$h && echo junk > w.out/cache/$h/result.json
wait $pid; r=$?
check '[ $r = 0 ] && valid_json w.out/cache/$h/job.json && [ -d w.out/cache/.damaged-$h-1 ] && grep -q "\"solved\": 8" w.out/manifest.json' \
  "a rename onto a damaged entry moves it aside; the new entry is in place"

# 4. One run per folder; a folder hypoload did not make is refused unless --force.
rm -rf w.out/cache/$h
"$HYPOLOAD" run w.study --plain --executor=echo:delay=1.5 >out1.txt 2>err1.txt &
pid=$!
sleep 0.5
run
wait $pid; r=$?
check '[ "$(rc)" = 1 ] && grep -q "another hypoload run is using this folder" err.txt && [ $r = 0 ]' \
  "a second run on a folder in use: exit 1, says another run holds it; the first completes"
mkdir mine && echo "my notes" > mine/notes.txt
run --out mine
check '[ "$(rc)" = 1 ] && grep -q "not made by hypoload" err.txt && [ "$(ls -A mine)" = notes.txt ]' \
  "a non-empty folder hypoload did not make: refused, left untouched"
run --out mine --force
check '[ "$(rc)" = 0 ] && [ -f mine/.hypoload-folder ] && [ -f mine/notes.txt ] && [ "$(solved)" = 8 ]' "--force writes into it and marks it"
run --out mine
check '[ "$(rc)" = 0 ] && [ "$(solved)" = 0 ]' "a marked folder needs no --force"
mkdir empty
run --out empty
check '[ "$(rc)" = 0 ] && [ -f empty/.hypoload-folder ]' "an existing empty folder is taken"

# 5. SIGKILL to the whole process group at random points: the next run reuses every finished
# entry and the cache and manifest stay valid.
rm -rf w.out
seed=$(od -An -N2 -tu2 /dev/urandom | tr -d ' ')
prev=0
for k in 1 2 3; do
  setsid sh -c 'echo $$ > pg.txt; exec "$@"' sh "$HYPOLOAD" run w.study --plain --executor=echo:delay=0.4 -j 2 >/dev/null 2>&1 &
  wait_s=$(awk -v s="$seed" -v k="$k" 'BEGIN { srand(s + k); printf "%.2f", 0.2 + rand() * 0.8 }')
  runpid=$!
  sleep "$wait_s"
  # The run may finish before the kill when earlier rounds left few jobs: that is a pass only
  # when it exited cleanly.
  if ! kill -9 -"$(cat pg.txt)" 2>/dev/null; then
    wait $runpid || fail "round $k: the run ended before the kill, exit $?"
    echo "  round $k: the run finished before the kill"
  fi
  wait
  n=$(ls w.out/cache 2>/dev/null | grep -vc '^\.')
  echo "  SIGKILL after ${wait_s}s (seed $seed): $n entries"
  [ -z "$(ls w.out/cache 2>/dev/null | grep "^\.damaged")" ] || fail "round $k: an entry was taken as damaged"
  [ "$n" -ge "$prev" ] || fail "round $k lost entries ($prev -> $n)"
  prev=$n
done
n=$(entries)
run -j 2
check '[ "$(rc)" = 0 ] && grep -q "^8 jobs: $n cached, $((8 - n)) to run" out.txt && [ "$(solved)" = $((8 - n)) ] && [ ! -s err.txt ]' \
  "after 3 SIGKILLs of the process group: the rerun reuses all $n finished entries and runs $((8 - n))"
check 'valid_json w.out/manifest.json w.out/cache/*/job.json w.out/cache/*/result.json && [ -z "$(ls -a w.out/cache | grep "^\.tmp")" ]' \
  "manifest and entries are valid JSON; no temporary left"

[ $fails = 0 ] || { echo "$fails failed"; exit 1; }
