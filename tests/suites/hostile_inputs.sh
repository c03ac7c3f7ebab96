#!/bin/sh
# hostile_inputs.sh: inputs and output folders a user (or another program) can turn against
# hypoload (issue 23): devices, FIFOs and directories given as tables, models and a study's
# motion, model or inverse-dynamics files are refused saying what they are (never read until
# memory runs out, never waited on); a symlink planted at a report temporary's old fixed name is
# never followed; concurrent reports into one folder both succeed.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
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

# names with a formula, a line break, a '|' and a terminal escape sequence: each output format
# shows them safely (CSV: a leading apostrophe inside quotes; Markdown: '\|', the line break as a
# space; terminal, Markdown and CSV: no ESC byte)
ESC=$(printf '\033')
python3 - "$SYN" "$T/evil.json" <<'P'
import json, sys
d = json.load(open(sys.argv[1]))
C = '=HYPERLINK("http://x","y")|\n\x1b[31mred'
TR = '@cmd|a\nb\x1b[2J'
for c in d['conditions']:
    if c['name'] == '1g': c['name'] = C
for j in d['jobs']:
    if j['condition'] == '1g': j['condition'] = C
    if j['trial'] == 'hop1': j['trial'] = TR
json.dump(d, open(sys.argv[2], 'w'))
P
"$HYPOLOAD" report --results "$T/evil.json" --out "$T/e" --no-figures --no-sto >"$T/o" 2>&1 || bad "report of hostile names failed: $(cat "$T/o")"
if grep -q "^synthetic01,\"'=HYPERLINK(\"\"http://x\"\",\"\"y\"\")|\$" "$T/e/jobs.csv" &&
   grep -q ",\"'@cmd|a\$" "$T/e/jobs.csv" && ! grep -q "$ESC" "$T/e/jobs.csv" &&
   ! grep -q '^[^"]*,=' "$T/e/jobs.csv"; then ok "CSV: formula names get an apostrophe, quoted; no escape byte"
else bad "CSV names: $(grep -a HYPERLINK "$T/e/jobs.csv" | head -2)"; fi
if grep -q '^| synthetic01 | =HYPERLINK("http://x","y")\\| ?\[31mred | @cmd\\|a b?\[2J | data |' "$T/e/jobs.md" &&
   ! grep -q "$ESC" "$T/e/jobs.md" && [ "$(grep -vc '^|' "$T/e/jobs.md")" = "$(grep -vc '^|' "$T/r/jobs.md")" ]; then
  ok "Markdown: '|' escaped, line breaks as spaces, no escape byte"
else bad "Markdown names: $(grep -a HYPERLINK "$T/e/jobs.md" | head -2)"; fi
# the terminal: run's progress lines (echo executor) show a condition name without its ESC byte
mkdir -p "$T/w/data" "$T/w/models"
echo '<OpenSimDocument/>' >"$T/w/models/m.osim"
echo m >"$T/w/data/hop_1.mot"
echo g >"$T/w/data/hop_1_grf.mot"
printf 'import "stdlib/protocols/cowburn2024" as paper\nsubject P01 {\n  mass = 79.9 kg\n  model = osim("models/m.osim")\n}\nproblem earth extends paper.tracking {\n  mesh = 10\n}\ncondition "=x|\033[31mred" {\n  gravity = 1 g0\n  problem = earth\n  trials = motion_files("data/hop_*.mot", grf = "data/hop_*_grf.mot")\n}\n' >"$T/w/w.study"
(cd "$T/w" && HYPOLOAD_STDLIB="$OLDPWD/stdlib" "$HYPOLOAD" run w.study --plain --executor=echo -j 1 >out.txt 2>err.txt); rc=$?
if [ $rc -eq 0 ] && grep -q '^\[1/2\] solved  P01/=x|?\[31mred/hop_1/' "$T/w/out.txt" && ! grep -q "$ESC" "$T/w/out.txt"; then
  ok "terminal: progress lines replace the escape byte of a name by '?'"
else bad "terminal names: exit $rc: $(cat -v "$T/w/out.txt" "$T/w/err.txt" | head -5)"; fi

# the terminal: `table` shows a column name from the file without its ESC byte
sed "s/	knee_angle_r	/	knee$(printf '\033')[2Jx	/" tests/trials/data/hop_moon_01.mot >"$T/esc.mot"
"$HYPOLOAD" table "$T/esc.mot" >"$T/o" 2>&1; rc=$?
if [ $rc -eq 0 ] && grep -q 'knee?\[2Jx' "$T/o" && ! grep -q "$ESC" "$T/o"; then ok "terminal: table shows a column name's escape byte as '?'"
else bad "table column name: exit $rc: $(cat -v "$T/o" | head -5)"; fi

exit $fail
