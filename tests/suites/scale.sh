#!/bin/sh
# scale.sh: `hypoload scale`: explicit flags on the bundled hopper, bad input, and OpenSim's
# Scale setup of oracle case 09 (skipped without the oracle).
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
M=stdlib/models/hopper2d.osim
t=${TMPDIR:-/tmp}/hl_scale_$$
mkdir -p "$t"
expect() { # description pattern command...
  what=$1; shift; pat=$1; shift
  if "$@" 2>&1 | grep -q -- "$pat"; then echo "ok: $what"; else echo "FAIL: $what (no '$pat')"; fail=1; fi
}
code() { # description expected-exit command...
  what=$1; shift; want=$1; shift
  "$@" >/dev/null 2>&1; got=$?
  if [ "$got" -eq "$want" ]; then echo "ok: $what"; else echo "FAIL: $what (exit $got, expected $want)"; fail=1; fi
}

# manual factors and a mass on the bundled model; the written model is one hypoload reads
expect "manual factors" "tibia_r  *1.100000 1.200000 0.900000" \
  "$HYPOLOAD" scale $M --scale tibia_r=1.1,1.2,0.9 --scale femur_r=1.05 --mass 80 -o "$t/s.osim" --scale-set "$t/f.xml"
expect "scaled model reads" "total mass 80.0000 kg" "$HYPOLOAD" inspect "$t/s.osim"
expect "scale set layout" "<segment>tibia_r</segment>" cat "$t/f.xml"
expect "knee translation multiplied" "<MultiplierFunction" cat "$t/s.osim"
code "scaled model scales again" 0 "$HYPOLOAD" scale "$t/s.osim" --scale pelvis=1.01 -o "$t/s2.osim"

# bad input: a clear message and exit 1, never a crash
expect "unknown body" "unknown body 'humerus_r' in the ScaleSet" "$HYPOLOAD" scale $M --scale humerus_r=1.1
expect "absent generic model" "none.osim: error: generic model: cannot open" "$HYPOLOAD" scale "$t/none.osim" --scale pelvis=1.1
expect "bad factor" "factors must be finite and > 0" "$HYPOLOAD" scale $M --scale pelvis=-1
expect "bad mass" "expected a mass in kg > 0" "$HYPOLOAD" scale $M --mass heavy
code "exit 1 on an unknown body" 1 "$HYPOLOAD" scale $M --scale humerus_r=1.1
code "usage" 1 "$HYPOLOAD" scale
printf '<OpenSimDocument><ScaleTool name="x">\n<ModelScaler>\n' > "$t/bad.xml"
expect "malformed setup names file and line" "bad.xml:3: malformed XML" "$HYPOLOAD" scale --setup "$t/bad.xml"

if [ -d "$O/09_gait2354_scale_ik" ]; then
  C=$O/09_gait2354_scale_ik
  cp "$C/setup/subject01_Setup_Scale.xml" "$C/model/gait2354_simbody.osim" "$C/input/gait2354_Scale_MarkerSet.xml" \
     "$C/input/subject01_static.trc" "$t/"
  expect "setup: pelvis factor" "pelvis  *1.024577" "$HYPOLOAD" scale --setup "$t/subject01_Setup_Scale.xml"
  [ -f "$t/subject01_scaledOnly.osim" ] && [ -f "$t/subject01_scaleSet_applied.xml" ] &&
    echo "ok: outputs beside the setup" || { echo "FAIL: outputs beside the setup"; fail=1; }
  [ -f "$t/subject01_simbody.osim" ] && [ -f "$t/subject01_static_output.mot" ] &&
    echo "ok: marker placement outputs" || { echo "FAIL: marker placement outputs"; fail=1; }
  expect "placed model reads" "^markers (39)" "$HYPOLOAD" inspect "$t/subject01_simbody.osim"
  expect "static pose in degrees" "inDegrees=yes" cat "$t/subject01_static_output.mot"
  expect "scaled model's mass" "total mass 72.6000 kg" "$HYPOLOAD" inspect "$t/subject01_scaledOnly.osim"
  expect "model named after the tool" "^model subject01 " "$HYPOLOAD" inspect "$t/subject01_scaledOnly.osim"
  # a marker of a measurement missing from the static trial
  sed 's/R.ASIS L.ASIS/R.ASIS X.Missing/' "$t/subject01_Setup_Scale.xml" > "$t/missing.xml"
  expect "measurement marker not on the model" "marker 'X.Missing' is not on the model" "$HYPOLOAD" scale --setup "$t/missing.xml"
  sed 's/R.ASIS L.ASIS/R.ASIS R.ASIS/' "$t/subject01_Setup_Scale.xml" > "$t/same.xml"
  expect "coinciding markers" "markers 'R.ASIS' and 'R.ASIS' coincide" "$HYPOLOAD" scale --setup "$t/same.xml"
  sed 's/R.ASIS\t/R.ASIX\t/' "$t/subject01_static.trc" > "$t/subject01_static_x.trc"
  expect "measurement marker not in the trial" "marker 'R.ASIS' is not in the static trial" \
    "$HYPOLOAD" scale --setup "$t/subject01_Setup_Scale.xml" --static "$t/subject01_static_x.trc" -o "$t/x.osim"
else
  skipped=1
  echo "SKIP: OpenSim's ScaleTool case (oracle case 09 absent: $O; HYPOLOAD_ORACLE sets the place)"
fi
rm -rf "$t"
[ "$fail" -eq 0 ] && [ "${skipped:-0}" -eq 1 ] && exit 77
exit $fail
