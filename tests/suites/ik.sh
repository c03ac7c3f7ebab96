#!/bin/sh
# ik.sh: `hypoload ik` on ../shared/oracle case 01 (gait10dof18musc walking, its IK setup): the
# .mot against OpenSim's (layout, every frame, coordinates within 0.1 deg / 0.1 mm) and the marker
# errors file (OpenSim's frame 1: RMS 0.0243811 m, max 0.0655043 m at R.Acromium, from its log);
# then bad input made from that trial: a task marker missing from the .trc, a ragged row, units
# in inches, a frame with no markers (reported, not filled), a bad --time, a missing setup.
set -u
fail=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}
[ -d "$O" ] || { echo "SKIP: the OpenSim oracle data are absent ($O; HYPOLOAD_ORACLE sets the place)"; exit 77; }
C=$O/01_gait10dof18musc_walk
M=$C/model/subject01.osim
S=$C/setup/walk_Setup_IK.xml
TRC=$C/input/subject01_walk.trc
t=${TMPDIR:-/tmp}/hl_ik_$$
mkdir -p "$t"
trap 'rm -rf "$t"' EXIT
expect_fail() { # NAME PATTERN CMD...: exit 1 and stderr matching PATTERN
  name=$1 pat=$2
  shift 2
  if "$@" >"$t/out" 2>"$t/err"; then echo "FAIL: $name: succeeded"; fail=1; return; fi
  grep -q -- "$pat" "$t/err" || { echo "FAIL: $name: expected '$pat' in:"; cat "$t/err"; fail=1; }
}

"$HYPOLOAD" ik "$M" --markers "$TRC" --setup "$S" -o "$t/walk.mot" >"$t/log" 2>&1 || { cat "$t/log"; fail=1; }
python3 - "$C" "$t" <<'PY' || fail=1
import math, sys
C, t = sys.argv[1], sys.argv[2]
def table(p):
    lines = open(p).read().splitlines()
    h = lines.index('endheader')
    return lines[:h], lines[h + 1].split('\t'), [list(map(float, l.split())) for l in lines[h + 2:] if l.strip()]
hr, nr, rr = table(C + '/reference/IK/subject01_walk_IK.mot')
ho, no, ro = table(t + '/walk.mot')
assert ho[0] == 'Coordinates' and 'inDegrees=yes' in ho and 'nRows=151' in ho, ho
assert no == nr, (no, nr)
assert len(ro) == len(rr) == 151
for j, n in enumerate(no[1:], 1):
    d = math.sqrt(sum((a[j] - b[j]) ** 2 for a, b in zip(ro, rr)) / len(ro))
    lim = 1e-4 if n in ('pelvis_tx', 'pelvis_ty') else 0.1
    assert d < lim, (n, d)
he, ne, re_ = table(t + '/walk_marker_errors.sto')
assert ne[:4] == ['time', 'total_squared_error', 'marker_error_RMS', 'marker_error_max'], ne
assert ne[4:] == ['marker_error_max_index', 'marker_count', 'status'], ne
names = dict(l.split('=', 1) for l in he if l.startswith('marker'))
f1 = re_[1]  # OpenSim's log counts frames from 0 at t = 0
assert abs(f1[0] - 0.0166667) < 1e-3 and abs(f1[2] - 0.0243811) < 2e-6 and abs(f1[3] - 0.0655043) < 2e-6, f1
assert names['marker%d' % int(f1[4])] == 'R.Acromium' and int(f1[5]) == 31 and int(f1[6]) == 0, f1
PY
grep -q "151 frames, 31 markers, 10 free coordinates" "$t/log" || { echo "FAIL: summary line"; cat "$t/log"; fail=1; }

# a marker of the setup's tasks absent from the .trc (renamed in the label line)
sed '4s/\tR.Acromium\t/\tR.Acromion\t/' "$TRC" >"$t/renamed.trc"
expect_fail "missing marker" "renamed.trc: error: marker 'R.Acromium' of the IK tasks is not in the marker file" \
  "$HYPOLOAD" ik "$M" --markers "$t/renamed.trc" --setup "$S" -o "$t/x.mot"
# a row with more columns than the markers
awk 'NR==10{print $0 "\t1\t2\t3\t4"; next}{print}' "$TRC" >"$t/ragged.trc"
expect_fail "ragged row" "ragged.trc:10:.*ragged row" "$HYPOLOAD" ik "$M" --markers "$t/ragged.trc" --setup "$S" -o "$t/x.mot"
# units other than mm, cm, m
sed '3s/\tmm\t/\tin\t/' "$TRC" >"$t/inches.trc"
expect_fail "units" "inches.trc:3:.*unknown marker Units 'in'" "$HYPOLOAD" ik "$M" --markers "$t/inches.trc" --setup "$S" -o "$t/x.mot"
# a frame whose markers are all NaN: solved from the others, reported as undetermined
awk -F'\t' 'BEGIN{OFS="\t"} NR==20{for(i=3;i<=125&&i<=NF;i++)$i="NaN"} {print}' "$TRC" >"$t/nan.trc"
"$HYPOLOAD" ik "$M" --markers "$t/nan.trc" --setup "$S" -o "$t/nan.mot" >"$t/out" 2>"$t/err" || { echo "FAIL: NaN frame run"; cat "$t/err"; fail=1; }
grep -q "1 frame(s) with too few markers" "$t/err" || { echo "FAIL: NaN frame not reported"; cat "$t/err"; fail=1; }
[ "$(awk -F'\t' '$7 == 1 {print $1, $6}' "$t/nan_marker_errors.sto")" = "0.21700000 0" ] ||
  { echo "FAIL: NaN frame status"; awk -F'\t' '$7 != 0' "$t/nan_marker_errors.sto"; fail=1; }
expect_fail "bad time" "--time '2,1'" "$HYPOLOAD" ik "$M" --markers "$TRC" --setup "$S" --time 2,1 -o "$t/x.mot"
expect_fail "missing setup" "nope.xml" "$HYPOLOAD" ik "$M" --markers "$TRC" --setup "$t/nope.xml" -o "$t/x.mot"
expect_fail "no output" "usage: hypoload ik" "$HYPOLOAD" ik "$M" --markers "$TRC"
# --time crops; without a setup every model marker in the file is a task (31 of its 39)
"$HYPOLOAD" ik "$M" --markers "$TRC" --time 0.5,0.6 -o "$t/crop.mot" >"$t/out" 2>&1 || { cat "$t/out"; fail=1; }
grep -q "^ik: 7 frames, 31 markers" "$t/out" || { echo "FAIL: cropped run"; cat "$t/out"; fail=1; }
[ $fail = 0 ] && echo "ik: ok"
exit $fail
