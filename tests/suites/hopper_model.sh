#!/bin/sh
# hopper_model.sh: the bundled model stdlib/models/hopper2d.osim through `hypoload inspect`,
# and the committed file is exactly what tools/gen_hopper2d.py writes.
set -u
fail=0
M=stdlib/models/hopper2d.osim
t=${TMPDIR:-/tmp}/hl_hopper_$$
mkdir -p "$t"
"$HYPOLOAD" inspect "$M" >"$t/out" 2>&1
rc=$?
[ $rc -eq 0 ] && echo "ok: inspect exits 0" || { echo "FAIL: inspect exit $rc"; fail=1; }
expect() { # description pattern
  if grep -q -- "$2" "$t/out"; then echo "ok: $1"; else echo "FAIL: $1 (no '$2')"; fail=1; fi
}
expect "no warnings" "^warnings (0)"
expect "total mass" "total mass 79.9000 kg"
expect "six coordinates" "^coordinates (6)"
expect "fifteen muscles" "^muscles (15)"
expect "DeGroote-Fregly muscles" "vasint_r *DeGrooteFregly2016Muscle"
expect "knee is a CustomJoint with spline translations" "knee_r *CustomJoint *femur_r -> tibia_r"
expect "contact sphere markers" "contact_sphere6_r *on toes_r"
if command -v python3 >/dev/null 2>&1; then
  if python3 tools/gen_hopper2d.py -o "$t/gen.osim" && cmp -s "$t/gen.osim" "$M"; then
    echo "ok: generator reproduces $M"
  else
    echo "FAIL: tools/gen_hopper2d.py output differs from $M (re-run it and commit)"; fail=1
  fi
  python3 tools/gen_hopper2d.py --lumbar pin -o "$t/lumbar.osim" &&
    "$HYPOLOAD" inspect "$t/lumbar.osim" >"$t/out" 2>&1
  expect "--lumbar pin: seven coordinates" "^coordinates (7)"
  expect "--lumbar pin: lumbar_extension" "back *PinJoint *pelvis -> torso  \[lumbar_extension\]"
  expect "--lumbar pin: no warnings" "^warnings (0)"
else
  echo "skip: python3 not found (generator check)"
fi
rm -rf "$t"
exit $fail
