#!/bin/sh
# report.sh: `hypoload report --results FILE --out DIR` on the committed synthetic results
# (tests/report/make_synthetic.py): tables compared numerically with the expected files the
# script computed, figures and per-trial .sto present, errors on bad input, and the HTML page
# opened in headless Chromium (every figure decoded, every table present, a screenshot).
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
R=tests/report
SYN=$R/synthetic_results.json

# the committed synthetic file and expected tables are exactly what the script writes
mkdir -p "$T/gen"
if python3 $R/make_synthetic.py "$T/gen" && cmp -s "$T/gen/synthetic_results.json" $SYN &&
   diff -r "$T/gen/expected" $R/expected >/dev/null; then ok "synthetic files are the script's output"
else bad "tests/report/ differs from make_synthetic.py output (rerun it and commit)"; fi

TABLES="table1_grf table2_joints quadriceps prescription"
compare() { # dir reltol abstol what
  for t in $TABLES; do
    if python3 $R/compare_csv.py $R/expected/$t.csv "$1/$t.csv" "$2" "$3"; then ok "$4: $t.csv"
    else bad "$4: $t.csv"; fi
  done
}

if "$HYPOLOAD" report --results $SYN --out "$T/a" >"$T/a.log" 2>&1; then ok "report runs"
else bad "report failed: $(cat "$T/a.log")"; fi
compare "$T/a" 1e-9 1e-12 "mean +- SD from the jobs"
# the analyses recomputed from the series: closed forms up to the trapezoid error (h = 5 ms)
"$HYPOLOAD" report --results $SYN --out "$T/b" --reanalyse --no-figures --no-sto >/dev/null 2>&1 || bad "--reanalyse failed"
compare "$T/b" 2e-3 1e-6 "reanalysed from the series"
# the comparison itself can fail
sed 's/^0.17g,0.17,3,0.98/0.17g,0.17,3,0.99/' "$T/a/table1_grf.csv" > "$T/wrong.csv"
if python3 $R/compare_csv.py $R/expected/table1_grf.csv "$T/wrong.csv" 1e-9 1e-12 >/dev/null; then bad "a perturbed table passed"
else ok "a perturbed table is caught"; fi

for t in $TABLES jobs; do
  [ -s "$T/a/$t.md" ] && grep -q '^|---|' "$T/a/$t.md" || bad "$t.md missing or not a Markdown table"
done
grep -q '| 0.17 g | 3 | 0.98 ± 0.06 | 0.19 ± 0.01 |' "$T/a/table1_grf.md" && ok "Table 1 Markdown row" || bad "Table 1 Markdown row"
grep -q 'failed' "$T/a/jobs.md" && grep -q 'Maximum_Iterations_Exceeded' "$T/a/jobs.md" && ok "failed jobs are listed" || bad "failed jobs listed"
n=0
for f in grf angles moments jrf activations quadriceps; do
  head -c 8 "$T/a/figures/$f.png" 2>/dev/null | od -An -c | grep -q 'P   N   G' || bad "figures/$f.png is not a PNG"
  grep -q '<svg' "$T/a/figures/$f.svg" 2>/dev/null || bad "figures/$f.svg is not an SVG"
  n=$((n + 1))
done
ok "$n figures as PNG and SVG"
nsto=$(ls "$T/a/trials/"*.sto 2>/dev/null | wc -l)
[ "$nsto" -eq 15 ] && ok "15 kept trials as .sto" || bad "expected 15 .sto files, found $nsto"
"$HYPOLOAD" table "$T/a/trials/synthetic01_1g_hop1_data.sto" --summary >/dev/null 2>&1 && ok ".sto reads back" || bad ".sto does not read back"

# errors: exit 1 with the file, line and column
printf '{"format": "hypoload-results", "schema_version": 1,\n "jobs": [{"subject": 3}]}\n' > "$T/bad.json"
"$HYPOLOAD" report --results "$T/bad.json" --out "$T/c" 2>"$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q "bad.json:2:23: \"subject\": expected a string" "$T/err" && ok "malformed file: located error" || bad "malformed file: rc $rc, $(cat "$T/err")"
head -c 5000 $SYN > "$T/trunc.json"
"$HYPOLOAD" report --results "$T/trunc.json" --out "$T/c" 2>"$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q "trunc.json:" "$T/err" && ok "truncated file: error" || bad "truncated file: rc $rc"
"$HYPOLOAD" report --results "$T/none.json" --out "$T/c" 2>/dev/null; [ $? -eq 1 ] && ok "missing file: exit 1" || bad "missing file"
"$HYPOLOAD" report --results $SYN 2>/dev/null; [ $? -eq 1 ] && ok "no --out: exit 1" || bad "no --out"
"$HYPOLOAD" report studies/x.study 2>"$T/err"; [ $? -eq 1 ] && grep -q "studies/x.study: cannot open" "$T/err" && ok "STUDY that does not exist: exit 1, says so" || bad "STUDY argument"
"$HYPOLOAD" report studies/hopping_hypogravity.study --out "$T/nothing" 2>"$T/err"; [ $? -eq 1 ] && grep -q "nothing/results.json: no results yet" "$T/err" && ok "STUDY without results: exit 1, says to run it" || bad "STUDY without results"
: > "$T/file"
"$HYPOLOAD" report --results $SYN --out "$T/file" 2>/dev/null; [ $? -eq 1 ] && ok "output path is a file: exit 1" || bad "output path is a file"

# headless Chromium
CHROME=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$CHROME" ]; then
  echo "SKIP: chromium is not installed and could not be (make deps installs Debian's chromium); browser checks skipped"
  exit $fail
fi
browse() { # out page chromium-options...
  out=$1; page=$2; shift 2
  prof=$(mktemp -d "$T/prof.XXXXXX")
  timeout 60 "$CHROME" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$prof" --virtual-time-budget=5000 "$@" "file://$page" > "$out" 2>"$T/chrome.err"
}
status() { grep -o '<p id="figure-status" data-loaded="[0-9]*" data-total="[0-9]*"' "$1" | sed 's/.*data-loaded="\([0-9]*\)" data-total="\([0-9]*\)"/\1 \2/'; }
browse "$T/dom.html" "$T/a/report.html" --dump-dom
s=$(status "$T/dom.html")
[ "$s" = "6 6" ] && ok "Chromium: 6 of 6 figures loaded" || bad "Chromium: figure status '$s' ($(tail -2 "$T/chrome.err"))"
for id in table1 table2 quadriceps prescription jobs; do
  grep -q "<table id=\"$id\">" "$T/dom.html" || bad "Chromium: table $id missing"
done
ok "Chromium: tables checked"
(cd "$T" && browse /dev/null "$T/a/report.html" --screenshot="$T/shot.png" --window-size=1280,7000)
[ -s "$T/shot.png" ] && ok "Chromium: screenshot" || bad "Chromium: no screenshot"
[ -n "${REPORT_KEEP:-}" ] && cp "$T/shot.png" "$REPORT_KEEP" 2>/dev/null
# SVG page with one figure deleted: the check sees 5 of 6 (it can fail, and SVGs decode)
"$HYPOLOAD" report --results $SYN --out "$T/d" --no-png --no-sto >/dev/null 2>&1
rm -f "$T/d/figures/jrf.svg"
browse "$T/dom2.html" "$T/d/report.html" --dump-dom
s=$(status "$T/dom2.html")
[ "$s" = "5 6" ] && ok "Chromium: a missing SVG figure is detected (5 of 6)" || bad "Chromium: SVG page status '$s'"
exit $fail
