#!/bin/sh
# install.sh: `make install` into a temporary prefix (the binary under test, not a rebuild), then
# a study outside the repository imports the stdlib protocol and a bundled model through the
# installed binary alone: no HYPOLOAD_STDLIB, no stdlib/ above the study, another working folder.
set -u
: "${HYPOLOAD:?}"
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unset HYPOLOAD_STDLIB
# a make of its own, not a child of the make running the tests (no jobserver to inherit)
submake() { env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s --no-print-directory "$@"; }

# 1. The layout.
if ! submake install PREFIX="$tmp/prefix" BIN="$HYPOLOAD" >"$tmp/install.log" 2>&1; then
  echo "FAIL: make install PREFIX=$tmp/prefix"; cat "$tmp/install.log"; exit 1
fi
for f in bin/hypoload share/hypoload/stdlib/units.study share/hypoload/stdlib/protocols/cowburn2024.study \
         share/hypoload/stdlib/adaptation/wisdom2015.study share/hypoload/stdlib/models/hopper2d.osim \
         share/hypoload/editors/study.vim share/man/man1/hypoload.1; do
  if [ -f "$tmp/prefix/$f" ]; then echo "ok: PREFIX/$f"; else echo "FAIL: PREFIX/$f not installed"; fail=1; fi
done
[ -x "$tmp/prefix/bin/hypoload" ] || { echo "FAIL: PREFIX/bin/hypoload is not executable"; fail=1; }

# 2. A study elsewhere finds the installed stdlib (protocol import, then a bundled model).
mkdir -p "$tmp/elsewhere/work"
cp tests/lang/protocol/cowburn2024_values.study "$tmp/elsewhere/protocol.study"
cat >"$tmp/elsewhere/bundled.study" <<'STUDY'
import "stdlib/protocols/cowburn2024" as paper
subject P01 {
  mass   = 80 kg
  model  = bundled("hopper2d")
}
STUDY
for s in protocol bundled; do
  if (cd "$tmp/elsewhere/work" && "$tmp/prefix/bin/hypoload" check --strict "../$s.study") >"$tmp/$s.log" 2>&1; then
    echo "ok: installed hypoload checks a $s study outside the repository"
  else
    echo "FAIL: installed hypoload check ../$s.study (from $tmp/elsewhere/work):"; sed 's/^/  /' "$tmp/$s.log"; fail=1
  fi
done
(cd "$tmp/elsewhere/work" && "$tmp/prefix/bin/hypoload" plan ../bundled.study --json) >"$tmp/plan.json" 2>&1
grep -q '"resolved": "[^"]*/bin/../share/hypoload/stdlib/models/hopper2d.osim"' "$tmp/plan.json" &&
  echo "ok: bundled(\"hopper2d\") is the installed model" ||
  { echo "FAIL: the bundled model is not the installed one:"; sed 's/^/  /' "$tmp/plan.json"; fail=1; }

# 3. $HYPOLOAD_STDLIB still comes first: an empty one makes the import fail.
mkdir -p "$tmp/empty"
if (cd "$tmp/elsewhere" && HYPOLOAD_STDLIB="$tmp/empty" "$tmp/prefix/bin/hypoload" check protocol.study) >"$tmp/env.log" 2>&1; then
  echo "FAIL: HYPOLOAD_STDLIB=$tmp/empty was not used"; fail=1
elif grep -q "$tmp/empty/protocols/cowburn2024.study" "$tmp/env.log"; then
  echo "ok: HYPOLOAD_STDLIB is looked at first"
else
  echo "FAIL: unexpected message with HYPOLOAD_STDLIB set:"; sed 's/^/  /' "$tmp/env.log"; fail=1
fi

# 4. DESTDIR stages the same tree under another root.
if submake install DESTDIR="$tmp/stage" PREFIX=/opt/hl BIN="$HYPOLOAD" >"$tmp/stage.log" 2>&1 &&
   [ -f "$tmp/stage/opt/hl/bin/hypoload" ] && [ -f "$tmp/stage/opt/hl/share/hypoload/stdlib/units.study" ]; then
  echo "ok: DESTDIR=$tmp/stage PREFIX=/opt/hl"
else
  echo "FAIL: make install DESTDIR=... PREFIX=/opt/hl"; cat "$tmp/stage.log"; fail=1
fi
exit $fail
