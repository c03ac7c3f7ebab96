#!/bin/sh
# lang_editors.sh: the editor grammars in docs/editors/ and the unit-table view stdlib/units.study
# are exactly what tools/gen_editors.sh makes from the interpreter's tables (so they cannot
# drift), and the grammars highlight a sample study as intended (TextMate regexes checked with Python's re, the Vim file inside Vim when present).
set -u
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. No drift: regenerate and compare byte for byte.
if ! sh tools/gen_editors.sh "$tmp/gen" "$tmp/gen/units.study" >"$tmp/gen.log" 2>&1; then
  echo "FAIL: tools/gen_editors.sh failed:"; cat "$tmp/gen.log"; exit 1
fi
for f in study.vim vscode/syntaxes/study.tmLanguage.json; do
  if diff -u "docs/editors/$f" "$tmp/gen/$f" >"$tmp/diff" 2>&1; then
    echo "ok: docs/editors/$f is up to date"
  else
    echo "FAIL: docs/editors/$f differs from the tables; run: sh tools/gen_editors.sh"
    head -n 20 "$tmp/diff"; fail=1
  fi
done
if diff -u stdlib/units.study "$tmp/gen/units.study" >"$tmp/diff" 2>&1; then
  echo "ok: stdlib/units.study is up to date"
else
  echo "FAIL: stdlib/units.study differs from lang/units_table.h; run: sh tools/gen_editors.sh"
  head -n 20 "$tmp/diff"; fail=1
fi

# 2. Every keyword, unit and builtin of the tables appears in both grammars.
${CC:-cc} -std=c11 -Ilang tools/editor_tables.c -o "$tmp/tables" && "$tmp/tables" >"$tmp/tables.txt"
missing=0
awk '$1 == "unit" { print $1, $2; next } { print $1, $3 }' "$tmp/tables.txt" >"$tmp/words.txt"
while read -r kind word; do
  for f in study.vim vscode/syntaxes/study.tmLanguage.json; do
    grep -qF -- "$word" "docs/editors/$f" || { echo "FAIL: $kind '$word' missing from $f"; missing=1; }
  done
done <"$tmp/words.txt"
if [ $missing = 0 ]; then echo "ok: $(wc -l <"$tmp/words.txt") table entries present in both grammars"
else fail=1; fi

# 3. The TextMate grammar: valid JSON, every regex compiles, numbers and units split right.
python3 - docs/editors/vscode/syntaxes/study.tmLanguage.json <<'PY' || fail=1
import json, re, sys
g = json.load(open(sys.argv[1]))
def walk(node):
    if isinstance(node, dict):
        for k, v in node.items():
            if k in ("match", "begin", "end"):
                re.compile(v)
            walk(v)
    elif isinstance(node, list):
        for v in node:
            walk(v)
walk(g)
q = re.compile(g["repository"]["quantity"]["match"])
cases = [("60 N/cm^2", "60", "N/cm^2"), ("3.37 %", "3.37", "%"), ("9.81 m/s^2", "9.81", "m/s^2"),
         ("35 ms", "35", "ms"), ("1e-5", "1e-5", None), ("0.17 g0", "0.17", "g0"),
         ("2 mass", "2", None), ("150 N*m", "150", "N*m"), ("5 deg)", "5", "deg")]
bad = 0
for text, num, unit in cases:
    m = q.search(text)
    got = (m.group(1), m.group(2)) if m else None
    if got != (num, unit):
        print("FAIL: TextMate quantity on %r: got %r, expected %r" % (text, got, (num, unit)))
        bad = 1
kw = [p for p in g["patterns"] if p.get("name") == "storage.type.declaration.study"][0]
if not re.search(kw["match"], "problem tracking") or re.search(kw["match"], "problems"):
    print("FAIL: declaration keyword regex"); bad = 1
if not bad:
    print("ok: TextMate grammar: JSON, regexes and %d quantity cases" % len(cases))
sys.exit(bad)
PY

# 4. The Vim syntax file, inside Vim (skipped when Vim is not installed).
if command -v vim >/dev/null 2>&1; then
  cat >"$tmp/sample.study" <<'STUDY'
# a comment
import "protocols/cowburn2024" as paper
let x = 79.9 kg * 1 g0 + 2 m/s^2 * 3.37 %
let s = "hop_{g}g\n"
problem tracking extends paper.tracking {
  cost.effort = integral(sum(m in muscles: activation(m)^2))
}
let y = m
STUDY
  # line col expected-group ('-' = no highlighting)
  cat >"$tmp/expect.txt" <<'EXP'
1 3 studyComment
2 1 studyKeyword
2 10 studyString
3 1 studyKeyword
3 10 studyNumber
3 14 studyUnit
3 21 studyUnit
3 28 studyUnit
3 30 studyUnit
3 32 studyUnit
3 41 studyUnit
3 39 studyNumber
4 14 studyDelimiter
4 15 studyInterpolation
4 18 studyEscape
5 1 studyDeclaration
5 18 studyKeyword
6 26 studyBuiltin
6 32 studyOperatorWord
6 35 studyModelQuantity
6 44 studyModelQuantity
8 9 -
EXP
  cat >"$tmp/probe.vim" <<VIM
syntax clear
unlet! b:current_syntax
source docs/editors/study.vim
let out = []
for line in readfile('$tmp/expect.txt')
  let [l, c, want] = split(line)
  let got = synIDattr(synID(str2nr(l), str2nr(c), 1), 'name')
  if got ==# '' | let got = '-' | endif
  call add(out, l . ' ' . c . ' ' . got)
endfor
call writefile(out, '$tmp/got.txt')
qa!
VIM
  vim -Nu NONE -i NONE -Es -c "source $tmp/probe.vim" "$tmp/sample.study" >/dev/null 2>&1
  if diff "$tmp/expect.txt" "$tmp/got.txt" >"$tmp/vdiff" 2>&1; then
    echo "ok: Vim highlights $(wc -l <"$tmp/expect.txt") probe positions as expected"
  else
    echo "FAIL: Vim highlighting (line col group; < expected, > got):"; cat "$tmp/vdiff"; fail=1
  fi
else
  echo "skip: vim not installed, Vim syntax file not exercised"
fi
exit $fail
