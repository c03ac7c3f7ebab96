#!/bin/sh
# term_names.sh: names from user files reach the terminal without their control characters
# (term_safe, include/hypoload/term.h): `inspect` of a model whose body name holds a C1 CSI,
# `check` of a study whose model and motion file names hold escape sequences (ESC [ and an OSC
# title change) print '?' in their place, never the bytes; `plan --json` escapes them (the C1 ones too). Needs no
# oracle data.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
M=$PWD/tests/models
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
E=$(printf '\033')
C1=$(printf '\302\233')
# no ESC, no BEL, no UTF-8 C1 (0xC2 0x80..0x9F) in file $1
clean() { ! LC_ALL=C grep -q "$(printf '[\033\007]')" "$1" && ! LC_ALL=C grep -q "$(printf '\302[\200-\237]')" "$1"; }

# inspect: a body named "tib<CSI>2Jia" (U+009B, legal in XML 1.0) and everything naming it
sed "s/tibia/tib${C1}2Jia/g" "$M/knee_forward.osim" >"$T/c1.osim"
"$HYPOLOAD" inspect "$T/c1.osim" >"$T/o" 2>&1; rc=$?
if [ $rc -eq 0 ] && clean "$T/o" && grep -q "^  tib?2Jia  *mass" "$T/o" && grep -q "femur -> tib?2Jia" "$T/o"; then
  ok "inspect: a body name with a C1 control prints as 'tib?2Jia'"
else bad "inspect: exit $rc: $(cat -v "$T/o" | head -20)"; fi

# check: model and motion files named with ESC sequences (a colour, an OSC window title)
cp "$M/knee_forward.osim" "$T/m${E}[31m.osim"
awk 'BEGIN { n = 101; print "Coordinates"; print "version=1"; print "nRows=" n; print "nColumns=2"
  print "inDegrees=yes"; print "endheader"; print "time\tknee_angle"
  for (i = 0; i < n; i++) printf "%.2f\t%.6f\n", i / 100, -60 + 55 * cos(6.2832 * i / 100) }' >"$T/run${E}]0;pwned$(printf '\007').mot"
cat >"$T/s.study" <<S
subject T01 {
  mass = 70 kg
  note = "a${C1}b"
}
model m {
  source = osim("m${E}[31m.osim")
}
condition "c" {
  gravity = 1 g0
  trials = motion_files("run*.mot")
}
S
(cd "$T" && "$HYPOLOAD" check s.study) >"$T/o" 2>&1; rc=$?
if [ $rc -eq 0 ] && clean "$T/o" && grep -q "model m: osim m?\[31m.osim" "$T/o" &&
   grep -q "trial run?\]0;pwned?: run?\]0;pwned?.mot" "$T/o" && grep -q "^  \[c\] run?\]0;pwned?: " "$T/o" &&
   grep -q 'note = "a?b"' "$T/o"; then
  ok "check: model and trial names with escape sequences print '?' for each control"
else bad "check: exit $rc: $(cat -v "$T/o" | head -30)"; fi
# a study error quoting the line with the name: the diagnostic is safe too (hl_error_quote)
printf 'subject T01 {\n  mass = 70 kg "\033[2J"\n}\n' >"$T/bad.study"
(cd "$T" && "$HYPOLOAD" check bad.study) >"$T/o" 2>&1; rc=$?
if [ $rc -eq 1 ] && clean "$T/o" && grep -q "error" "$T/o"; then ok "check: a diagnostic quoting an escape sequence prints it as '?'"
else bad "check bad.study: exit $rc: $(cat -v "$T/o" | head -10)"; fi
# plan --json: the names escaped as JSON (\u001b, \u0007, the C1 \u009b), nothing raw
(cd "$T" && "$HYPOLOAD" plan s.study --json) >"$T/o" 2>&1; rc=$?
if [ $rc -eq 0 ] && clean "$T/o" && grep -q 'run\\u001b\]0;pwned\\u0007' "$T/o" &&
   grep -q '"note": "a\\u009bb"' "$T/o"; then ok "plan --json: escapes the controls"
else bad "plan --json: exit $rc: $(cat -v "$T/o" | head -10)"; fi
exit $fail
