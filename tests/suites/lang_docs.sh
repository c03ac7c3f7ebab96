#!/bin/sh
# lang_docs.sh: every example in docs/LANGUAGE.md is checked by `hypoload check`.
#
# Marking (agreed with the interpreter's author, tools/REQUESTS-for-interp.md R5):
#   ```study        a complete study file: check must exit 0 with no diagnostics;
#   ```study-error  a complete study file that must fail: its `# expect: LINE:COL: error: MSG`
#                   comments give the exact diagnostics (as in tests/lang/errors/) and
#                   `# exit: N` the exit code;
#   ```text, ```sh, ```c, ...  not a study example, not checked.
# A fence without a language is an error: an unmarked example would silently go untested.
# Each block is written to a temporary file (named after its line in the document) and checked
# from the project root, so imports resolve through the stdlib search. The suite also fails
# when the document has no ```study block at all, or a fence is left open.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
doc=${1:-docs/LANGUAGE.md}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0; n=0

# Split the document: one file per study block, named docNNNN.study / docNNNN.study-error
# where NNNN is the line of the opening fence.
awk -v dir="$tmp" '
  /^[ ]*```/ {
    if (inblock) { inblock = 0; close(out); next }
    lang = $0; sub(/^[ ]*```/, "", lang); sub(/[ \t].*$/, "", lang)
    inblock = 1
    if (lang == "") print NR > (dir "/UNMARKED")
    if (lang == "study" || lang == "study-error") {
      out = sprintf("%s/doc%04d.%s", dir, NR, lang); keep = 1; printf "" > out
    } else keep = 0
    next
  }
  inblock && keep { print > out }
  END { if (inblock) { print "unterminated code fence" > (dir "/UNTERMINATED") } }
' "$doc"
if [ -e "$tmp/UNTERMINATED" ]; then echo "FAIL: $doc has an unterminated code fence"; fail=1; fi
if [ -e "$tmp/UNMARKED" ]; then
  echo "FAIL: $doc: code fences without a language (write \`\`\`study, \`\`\`text, ...) at lines:" \
       $(cat "$tmp/UNMARKED"); fail=1; rm -f "$tmp/UNMARKED"
fi

for f in "$tmp"/doc*; do
  [ -e "$f" ] || continue
  n=$((n + 1))
  line=$(basename "$f" | sed 's/^doc0*\([0-9]*\)\..*/\1/')
  case $f in
    *.study-error) study=${f%.study-error}.study; mode=error ;;
    *) study=$f; mode=ok ;;
  esac
  [ "$study" = "$f" ] || mv "$f" "$study"
  timeout 20 "$HYPOLOAD" check "$study" >"$tmp/out" 2>"$tmp/err"; rc=$?
  grep -E '^[^ |].*:[0-9]+:[0-9]+: (error|warning|note): ' "$tmp/err" >"$tmp/got" || true
  if [ $mode = ok ]; then
    if [ $rc -ne 0 ] || [ -s "$tmp/got" ]; then
      echo "FAIL: $doc:$line: example does not check (exit $rc):"; sed 's/^/    | /' "$tmp/err" | head -n 12
      fail=1
    else echo "ok: $doc:$line"; fi
  else
    want_rc=$(sed -n 's/^# exit: *\([0-9]*\).*/\1/p' "$study" | head -n 1)
    sed -n 's/^# expect: //p' "$study" | sed "s|^|$study:|" >"$tmp/want"
    if [ -z "$want_rc" ] || [ ! -s "$tmp/want" ]; then
      echo "FAIL: $doc:$line: study-error block without '# expect:' and '# exit:' lines"; fail=1
    elif [ "$rc" != "$want_rc" ] || ! cmp -s "$tmp/want" "$tmp/got"; then
      echo "FAIL: $doc:$line: error example: exit $rc (expected $want_rc); < expected, > got:"
      diff "$tmp/want" "$tmp/got" | grep '^[<>]' | sed "s|$tmp/||g; s/^/    /"; fail=1
    else echo "ok: $doc:$line (error example)"; fi
  fi
done
if [ $n -eq 0 ]; then echo "FAIL: $doc has no \`\`\`study example"; fail=1; fi
echo "doc examples: $n checked"
exit $fail
