#!/bin/sh
# inspect.sh: `hypoload inspect MODEL.osim` on the oracle models and on bad input.
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
t=${TMPDIR:-/tmp}/hl_inspect_$$
mkdir -p "$t"
expect() { # description pattern command...
  what=$1; shift; pat=$1; shift
  if "$@" 2>&1 | grep -q -- "$pat"; then echo "ok: $what"; else echo "FAIL: $what (no '$pat')"; fail=1; fi
}
expect "arm26 muscles" "^muscles (6)" "$HYPOLOAD" inspect $O/05_arm26_elbow_flex/model/arm26.osim
expect "Rajagopal coordinates" "^coordinates (39)" "$HYPOLOAD" inspect $O/models/Rajagopal2016.osim
expect "Rajagopal locked/clamped" "(8 locked, 37 clamped)" "$HYPOLOAD" inspect $O/models/Rajagopal2016.osim
expect "coupler listed" "knee_angle_r_beta = f(knee_angle_r)" "$HYPOLOAD" inspect $O/models/Rajagopal2016.osim
expect "ranges in degrees" "knee_angle_r .*range \[ *-120.000," "$HYPOLOAD" inspect $O/01_gait10dof18musc_walk/model/subject01.osim
expect "probe warning" "warning: <ProbeSet>" "$HYPOLOAD" inspect $O/01_gait10dof18musc_walk/model/subject01_metabolics.osim
printf '<OpenSimDocument><Model name="x">\n<BodySet>\n' > "$t/bad.osim"
expect "malformed XML names file and line" "bad.osim:3: malformed XML" "$HYPOLOAD" inspect "$t/bad.osim"
expect "missing file" "cannot open" "$HYPOLOAD" inspect "$t/none.osim"
"$HYPOLOAD" inspect "$t/bad.osim" >/dev/null 2>&1; [ $? -eq 1 ] && echo "ok: exit 1 on bad model" || { echo "FAIL: exit code"; fail=1; }
"$HYPOLOAD" inspect >/dev/null 2>&1; [ $? -eq 1 ] && echo "ok: usage" || { echo "FAIL: usage exit"; fail=1; }
rm -rf "$t"
exit $fail
