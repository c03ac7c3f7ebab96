#!/bin/sh
# no_external_refs.sh: nothing a user reads cites a file outside the repository, and every
# citation of the method's formulation can be followed into docs/FORMULATION.md.
# Usage: no_external_refs.sh [ROOT] (default: .).
#
# Scanned: every text file under docs/, stdlib/, studies/, src/, lang/, app/, include/, and
# README.md (tests/ and mk/ may read the validation data set at its default place). Rules:
#   1. no file mentions "../shared" or "shared/spec", "shared/bench", "shared/oracle"; the one
#      exception is a line that also names HYPOLOAD_ORACLE (it documents that variable's default);
#   2. no file cites the old path "spec/FORMULATION" (the formulation is docs/FORMULATION.md);
#   3. a file that uses the short form "F§n" names docs/FORMULATION.md (where it defines it);
#   4. every section a file cites, written "FORMULATION.md §N", "FORMULATION.md N.M",
#      "FORMULATION.md section N", "FORMULATION §N", "FORMULATION N.M" or "F§N.M", is a heading
#      "## N." or "### N.M" of docs/FORMULATION.md (deeper numbers such as 6.4.4 name an item
#      of section 6.4 and are checked as 6.4).
set -u
root=${1:-.}
cd "$root" || exit 2
doc=docs/FORMULATION.md
fail=0
bad() { echo "FAIL: $*"; fail=1; }
[ -r "$doc" ] || { echo "FAIL: no $doc"; exit 1; }

files=$(find docs stdlib studies src lang app include -type f 2>/dev/null | sort; echo README.md)
files=$(for f in $files; do [ -f "$f" ] && grep -Iq . "$f" && echo "$f"; done)
nfiles=$(printf '%s\n' "$files" | grep -c .)

# 1 and 2
hits=$(printf '%s\n' "$files" | xargs grep -nE '\.\./shared|shared/(spec|bench|oracle)' /dev/null | grep -v 'HYPOLOAD_ORACLE')
[ -n "$hits" ] && { bad "references to files outside the repository:"; printf '%s\n' "$hits"; }
hits=$(printf '%s\n' "$files" | xargs grep -n 'spec/FORMULATION' /dev/null)
[ -n "$hits" ] && { bad "the old formulation path (use docs/FORMULATION.md):"; printf '%s\n' "$hits"; }

# 3
for f in $(printf '%s\n' "$files" | xargs grep -l 'F§' /dev/null); do
  [ "$f" = "$doc" ] && continue
  grep -q 'docs/FORMULATION\.md' "$f" || bad "$f uses \"F§n\" without naming docs/FORMULATION.md"
done

# 4: the sections the document has, then every cited number against them
sections=$(sed -n 's/^##* \([0-9][0-9]*\(\.[0-9][0-9]*\)*\)\.\{0,1\} .*/\1/p' "$doc")
[ -n "$sections" ] || bad "$doc has no numbered sections"
ncited=0
cited=$(printf '%s\n' "$files" | xargs grep -ohE 'FORMULATION(\.md)? (§|section |sections )?[0-9]+(\.[0-9]+)*|F§[0-9]+(\.[0-9]+)*' /dev/null |
  sed -E 's/.*(§|section |sections | )([0-9])/\2/; s/^F§//' | sed -E 's/^([0-9]+(\.[0-9]+)?).*/\1/' | sort -u)
for n in $cited; do
  ncited=$((ncited + 1))
  printf '%s\n' "$sections" | grep -qx "$n" || {
    where=$(printf '%s\n' "$files" | xargs grep -nE "(FORMULATION(\.md)? (§|section |sections )?|F§)$n([^0-9.]|\.[^0-9]|$)" /dev/null | head -3)
    bad "section $n is cited but $doc has no heading for it: $where"
  }
done
echo "$nfiles files scanned; $ncited distinct sections cited, all checked against $doc"
exit $fail
