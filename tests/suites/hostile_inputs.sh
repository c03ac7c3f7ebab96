#!/bin/sh
# hostile_inputs.sh: inputs and output folders a user (or another program) can turn against
# hypoload (issue 23): devices, FIFOs and directories given as tables, models and a study's
# motion, model or inverse-dynamics files are refused saying what they are (never read until
# memory runs out, never waited on); a symlink planted at a report temporary's old fixed name is
# never followed; concurrent reports into one folder both succeed.
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkfifo "$T/fifo.mot"
mkdir "$T/dir.mot"
SYN=tests/report/synthetic_results.json

# table and inspect: refused at once with the file and what it is (a FIFO would block, /dev/zero
# would grow until memory runs out); the timeout catches a hang
for cmd in table inspect; do
  for f in /dev/zero "$T/fifo.mot" "$T/dir.mot"; do
    case $f in /dev/zero) what="is a character device" ;; *fifo*) what="is a FIFO (named pipe)" ;; *) what="is a directory" ;; esac
    timeout 20 "$HYPOLOAD" $cmd "$f" >"$T/o" 2>&1; rc=$?
    if [ $rc -eq 1 ] && grep -q "$f: $what, not a regular file" "$T/o"; then ok "$cmd $f: exit 1, says it $what"
    else bad "$cmd $f: exit $rc: $(head -c 300 "$T/o")"; fi
  done
done

# a study's motion file, model and inverse-dynamics file: check says what each is
cat >"$T/s.study" <<'S'
subject T01 {
  mass = 70 kg
}
model m {
  source = osim("fifo.mot")
}
condition "c" {
  gravity = 1 g0
  trials = motion_files("fifo.mot", crop = touchdown_to_touchdown(before = 0.15 s))
}
condition "d" {
  gravity = 1 g0
  trials = motion_files("dir.mot", crop = touchdown_to_touchdown(before = 0.15 s))
}
condition "z" {
  gravity = 1 g0
  trials = motion_files("/dev/zero", crop = touchdown_to_touchdown(before = 0.15 s))
}
S
timeout 20 "$HYPOLOAD" check "$T/s.study" >"$T/o" 2>&1; rc=$?
if [ $rc -eq 0 ] && grep -q "motion file '$T/fifo.mot' is a FIFO (named pipe)" "$T/o" &&
   grep -q "motion file '$T/dir.mot' is a directory" "$T/o" &&
   grep -q "motion file '/dev/zero' is a character device" "$T/o" && ! grep -q "does not exist" "$T/o"; then
  ok "check: motion files that are a FIFO, a directory and a device say so"
else bad "check: exit $rc: $(cat "$T/o")"; fi
timeout 20 "$HYPOLOAD" check --strict "$T/s.study" >"$T/o" 2>&1; rc=$?
if [ $rc -eq 1 ] && grep -q "s.study:5:[0-9]*: error: model file '$T/fifo.mot' is a FIFO" "$T/o" &&
   grep -q "s.study:9:[0-9]*: error: motion file '$T/fifo.mot' is a FIFO" "$T/o" &&
   grep -q "s.study:13:[0-9]*: error: motion file '$T/dir.mot' is a directory" "$T/o" &&
   grep -q "s.study:17:[0-9]*: error: motion file '/dev/zero' is a character device" "$T/o"; then
  ok "check --strict: located errors say what the model and motion files are"
else bad "check --strict: exit $rc: $(cat "$T/o")"; fi
# inverse dynamics: a directory where the file should be
mkdir -p "$T/id/data" "$T/id/data/hop_moon_01_id.sto"
cp tests/trials/data/hop_moon_01.mot tests/trials/data/hop_moon_01_grf.mot "$T/id/data/"
cat >"$T/id/id.study" <<'S'
subject T01 {
  mass = 70 kg
}
condition "moon" {
  gravity = 1 g0
  trials = motion_files("data/hop_moon_*.mot", grf = "data/hop_moon_*_grf.mot",
                        crop = touchdown_to_touchdown(before = 0.15 s))
  inverse_dynamics = "data/\{trial\}_id.sto"
}
S
timeout 20 "$HYPOLOAD" check "$T/id/id.study" >"$T/o" 2>&1; rc=$?
if grep -q "inverse dynamics file '.*hop_moon_01_id.sto' is a directory" "$T/o"; then
  ok "check: an inverse-dynamics file that is a directory says so"
else bad "check inverse dynamics: exit $rc: $(cat "$T/o")"; fi

# report: a symlink planted at the old fixed temporary name must not be followed
"$HYPOLOAD" report --results $SYN --out "$T/r" --no-figures --no-sto >/dev/null 2>&1 || bad "first report failed"
echo "keep me" >"$T/victim"
for t in table1_grf.md table1_grf.csv jobs.md report.html; do ln -sf "$T/victim" "$T/r/$t.tmp"; done
if "$HYPOLOAD" report --results $SYN --out "$T/r" --no-figures --no-sto >"$T/o" 2>&1 &&
   [ "$(cat "$T/victim")" = "keep me" ] && grep -q "Table 1" "$T/r/table1_grf.md"; then
  ok "report: a symlink at a temporary's old name leaves its target untouched"
else bad "report with planted symlinks: victim now $(head -c 80 "$T/victim"): $(cat "$T/o")"; fi

# two reports into one folder at once both succeed, 20 times over
n=0
i=0
while [ $i -lt 20 ]; do
  "$HYPOLOAD" report --results $SYN --out "$T/c" --no-figures --no-sto >"$T/c1" 2>&1 & p1=$!
  "$HYPOLOAD" report --results $SYN --out "$T/c" --no-figures --no-sto >"$T/c2" 2>&1 & p2=$!
  wait $p1; r1=$?
  wait $p2; r2=$?
  [ $r1 -eq 0 ] && [ $r2 -eq 0 ] && n=$((n + 1))
  i=$((i + 1))
done
left=$(ls -a "$T/c" | grep -c '\.tmp')
[ $n -eq 20 ] && [ "$left" -eq 0 ] && ok "20 pairs of concurrent reports all succeed, no temporaries left" ||
  bad "concurrent reports: $n of 20 pairs succeeded, $left temporaries left: $(cat "$T/c1" "$T/c2")"

exit $fail
