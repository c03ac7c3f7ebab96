#!/bin/sh
# gen_editors.sh: regenerates the editor grammars in docs/editors/ from the interpreter's tables.
#
#   sh tools/gen_editors.sh                 write docs/editors/study.vim,
#                                           docs/editors/vscode/syntaxes/study.tmLanguage.json
#                                           and stdlib/units.study (the unit table's view)
#   sh tools/gen_editors.sh OUTDIR [UNITS]  write them under OUTDIR (and UNITS) instead (tests
#                                           diff the two)
#
# The tables (lang/keywords.h, lang/units_table.h, lang/builtins_table.h) are read through the C
# preprocessor by tools/editor_tables.c, then tools/gen_editors.py writes the grammars.
set -eu
cd "$(dirname "$0")/.."
out=${1:-docs/editors}
units=${2:-}
[ $# -gt 0 ] || units=stdlib/units.study
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
${CC:-cc} -std=c11 -Wall -Wextra -Werror -Ilang tools/editor_tables.c -o "$tmp/editor_tables"
"$tmp/editor_tables" > "$tmp/tables.txt"
mkdir -p "$out/vscode/syntaxes"
python3 tools/gen_editors.py "$out" $units < "$tmp/tables.txt"
