#!/bin/sh
# fuzz_dict.sh: prints a libFuzzer dictionary for the study language on stdout: every keyword,
# unit and builtin of the interpreter's tables, plus the punctuation and idioms of the syntax.
set -eu
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
${CC:-cc} -std=c11 -Ilang tools/editor_tables.c -o "$tmp/tables"
"$tmp/tables" | awk '{ w = $NF; gsub(/\\/, "\\\\", w); gsub(/"/, "\\\"", w); printf "\"%s\"\n", w }'
for tok in '{' '}' '(' ')' '[' ']' ',' '.' ':' '=' '==' '!=' '<=' '>=' '=>' '^' '*' '/' '+' '-' \
           '#' '"' '\"' '{g}' ' in ' ' extends ' 'sum(m in muscles: ' 'integral(' ' N/cm^2' \
           ' m/s^2' ' N*m' ' g0' '1e-5' '0.17' 'P01.mass' 'cost.effort = '; do
  printf '"%s"\n' "$(printf '%s' "$tok" | sed 's/\\/\\\\/g; s/"/\\"/g')"
done
printf '"\\x0A"\n'   # newline ends statements
