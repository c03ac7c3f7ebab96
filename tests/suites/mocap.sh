#!/bin/sh
# mocap.sh: a study that starts from motion capture (motion_capture(...) trials, issue 21) on the
# hopper with markers (tests/mocap/, gen_mocap.sh: the markers are the model's forward kinematics
# along a known hop). `hypoload check` solves the trial's IK and loads it (marker errors on the
# trial's line); bad input (a task marker absent from the .trc, a missing IK setup, a subject
# without a model, no model marker in the .trc) is an error at the study's line; `hypoload run`
# solves IK and tracks (10 intervals, no muscles: ~25 s CPU under ASan), with ik.mot and the
# marker errors in the job's cache folder, results.json and the jobs table; a rerun reuses the
# cache and a changed .trc or IK setup makes a new key (the echo executor).
set -u
fail=0
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
S=tests/mocap
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
near_mot() { # A.mot B.mot TOL: every column of A within TOL of B's same column, same rows
  python3 - "$1" "$2" "$3" <<'PY'
import sys
def tab(p):
    L = open(p).read().splitlines(); h = L.index('endheader')
    return L[h + 1].split('\t'), [list(map(float, l.split())) for l in L[h + 2:] if l.strip()]
(na, a), (nb, b), tol = tab(sys.argv[1]), tab(sys.argv[2]), float(sys.argv[3])
assert len(a) == len(b), (len(a), len(b))
worst = max(abs(x[j] - y[nb.index(n)]) for j, n in enumerate(na) for x, y in zip(a, b))
print('largest difference', worst)
sys.exit(worst > tol)
PY
}

out=$("$HYPOLOAD" check $S/hop_mocap.study 2>&1); rc=$?
line=$(echo "$out" | grep "^  \[1 g\] hop_1g_01: ")
[ $rc -eq 0 ] && echo "$out" | grep -q "trial hop_1g_01: .*hop_1g_01.trc (markers, IK with every model marker in it)" &&
  echo "$line" | grep -q "2 touchdowns.*IK of 95 frames (12 markers): marker error RMS 0.00 mm, max 0.00 mm" &&
  ok "check: the marker trial solved by IK and loaded" || bad "check: $rc $out"

# an IK setup: weights, a task the model lacks (left out, as OpenSim), then one the .trc lacks
cp $S/* "$T/"
setup() { # NAME MARKER...: an IKTaskSet with these marker tasks
  f=$1; shift
  { printf '<?xml version="1.0"?>\n<OpenSimDocument Version="30000">\n<InverseKinematicsTool>\n<IKTaskSet><objects>\n'
    for m in "$@"; do printf '<IKMarkerTask name="%s"><apply>true</apply><weight>2</weight></IKMarkerTask>\n' "$m"; done
    printf '</objects></IKTaskSet>\n<time_range>0.015 0.925</time_range>\n</InverseKinematicsTool>\n</OpenSimDocument>\n'; } >"$T/$f"
}
setup ik.xml asis_r psis_r knee_r ankle_r contact_sphere1_r contact_sphere4_r no_such_marker
sed 's|motion_capture("hop_\*.trc",|motion_capture("hop_*.trc", ik = "ik.xml",|' $S/hop_mocap.study >"$T/s.study"
out=$("$HYPOLOAD" check "$T/s.study" 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "IK of 91 frames (6 markers)" && ok "an IK setup's tasks and time range" ||
  bad "setup: $rc $out"
setup ik.xml asis_r psis_r knee_r ankle_r contact_sphere1_r contact_sphere4_r shank_r
python3 - "$T/hop_1g_01.trc" <<'PY'
import sys  # drop the shank_r marker (the 5th: columns 2 + 12..14) from the .trc
p = sys.argv[1]; L = open(p).read().split('\n')
def cut(l, i0, n):
    f = l.split('\t'); return '\t'.join(f[:i0] + f[i0 + n:])
L[2] = L[2].replace('\t12\t', '\t11\t')
L[3] = cut(L[3], 2 + 12, 3)
L[4] = cut(L[4], 2 + 12, 3)
L = L[:5] + [cut(l, 2 + 12, 3) if l.strip() else l for l in L[5:]]
open(p, 'w').write('\n'.join(L))
PY
out=$("$HYPOLOAD" check "$T/s.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "s.study:20:[0-9]*: error: trial 'hop_1g_01' (condition '1 g'): .*shank_r" &&
  ok "a task marker absent from the .trc: an error at the study's line" || bad "absent marker: $rc $out"
cp $S/hop_1g_01.trc "$T/"
sed 's|ik = "ik.xml"|ik = "nothere.xml"|' "$T/s.study" >"$T/m.study"
out=$("$HYPOLOAD" check --strict "$T/m.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "m.study:20:[0-9]*: error: IK setup '.*nothere.xml' does not exist" &&
  ok "--strict: a missing IK setup is an error at its field" || bad "missing setup: $rc $out"
out=$("$HYPOLOAD" check "$T/m.study" 2>&1); rc=$?
echo "$out" | grep -q "m.study:20:[0-9]*: file missing: .*IK setup '.*nothere.xml' does not exist" &&
  ok "a missing IK setup is a note without --strict" || bad "missing setup note: $rc $out"
sed 's|^  model = .*||' $S/hop_mocap.study >"$T/n.study"
out=$("$HYPOLOAD" check "$T/n.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "n.study:20:[0-9]*: error: .*motion_capture needs the subject's model" &&
  ok "no model: an error at the trial" || bad "no model: $rc $out"
sed 's|<Marker name="|<Marker name="x_|' $S/hopper2d_markers.osim >"$T/other.osim"
sed 's|hopper2d_markers.osim|other.osim|' $S/hop_mocap.study >"$T/f.study"
out=$("$HYPOLOAD" check "$T/f.study" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "f.study:20:[0-9]*: error: .*no marker of the model" &&
  ok "no model marker in the .trc: an error" || bad "no marker: $rc $out"

# run: IK then tracking; the IK and its errors in the job's folder, results.json, the report
if "$HYPOLOAD" run $S/hop_mocap.study --out "$T/out" -j 1 --plain >"$T/log" 2>&1; then
  d=$(ls -d "$T"/out/cache/*/ | head -n 1)
  [ -f "$d/ik.mot" ] && [ -f "$d/ik_marker_errors.sto" ] && near_mot "$d/ik.mot" studies/hopping_hypogravity/data/hop_1g_01.mot 1e-3 &&
    ok "run: ik.mot in the job's folder, the hop's coordinates within 1e-3 deg/m" || bad "ik.mot: $(ls "$d")"
  python3 - "$T/out/results.json" <<'PY' && ok "results.json: the marker errors" || bad "results.json marker errors"
import json, sys
j = json.load(open(sys.argv[1]))['jobs'][0]
me = j['marker_errors']
assert j['status'] == 'converged', j['status']
assert me['frames'] == 95 and me['markers'] == 12 and 0 <= me['rms'] < 1e-5 and me['rms'] <= me['max'] < 1e-5, me
assert me['max_marker'], me
PY
  grep -q "IK marker errors" "$T/out/report/jobs.md" && grep -q "RMS 0.00 mm, max 0.00 mm (.* at .* s), 95 frames" "$T/out/report/jobs.md" &&
    ok "the report's jobs table: marker errors" || bad "jobs.md: $(cat "$T/out/report/jobs.md")"
  "$HYPOLOAD" run $S/hop_mocap.study --out "$T/out" -j 1 --plain >"$T/log2" 2>&1 && grep -q "(1 from the cache)" "$T/log2" &&
    ok "rerun: from the cache" || bad "rerun: $(cat "$T/log2")"
else
  bad "run: $(cat "$T/log")"
fi
# the key hashes the .trc and the IK setup (echo executor: no solve)
E=--executor=echo
"$HYPOLOAD" run "$T/s.study" --out "$T/e" $E --plain >/dev/null 2>&1
"$HYPOLOAD" run "$T/s.study" --out "$T/e" $E --plain >"$T/l1" 2>&1
sed -i 's|<weight>2</weight>|<weight>3</weight>|' "$T/ik.xml"
"$HYPOLOAD" run "$T/s.study" --out "$T/e" $E --plain >"$T/l2" 2>&1
sed -i '7s/12\.2182/12.2183/' "$T/hop_1g_01.trc"
"$HYPOLOAD" run "$T/s.study" --out "$T/e" $E --plain >"$T/l3" 2>&1
grep -q "(1 from the cache)" "$T/l1" && grep -q "(0 from the cache)" "$T/l2" && grep -q "(0 from the cache)" "$T/l3" &&
  ok "the cache key hashes the .trc and the IK setup" || bad "keys: $(cat "$T/l1" "$T/l2" "$T/l3")"

# the committed files are what the generator writes
mkdir -p "$T/g/tests/mocap" "$T/g/stdlib/models" "$T/g/studies/hopping_hypogravity/data" &&
  cp $S/gen_mocap.sh $S/trc_markers.py "$T/g/tests/mocap/" && cp stdlib/models/hopper2d.osim "$T/g/stdlib/models/" &&
  cp studies/hopping_hypogravity/data/hop_1g_01.mot studies/hopping_hypogravity/data/hop_1g_01_grf.mot "$T/g/studies/hopping_hypogravity/data/" &&
  H=$(cd "$(dirname "$HYPOLOAD")" && pwd)/$(basename "$HYPOLOAD") && (cd "$T/g" && sh tests/mocap/gen_mocap.sh "$H" >/dev/null) &&
  for f in hopper2d_markers.osim hop_1g_01.trc hop_1g_01_grf.mot; do cmp -s "$T/g/tests/mocap/$f" "$S/$f" || exit 1; done &&
  ok "tests/mocap = gen_mocap.sh output" || bad "tests/mocap differs from the generator"

# oracle case 09 (gait2354, OpenSim's scaled subject01 model, the walking trial and its IK setup:
# 31 marker tasks, coordinate tasks, 0.4-1.6 s): the study made here with the oracle's paths; its
# IK (check's line) is `hypoload ik`'s on the same inputs (docs/IK.md has that against OpenSim)
O=${HYPOLOAD_ORACLE:-../shared/oracle}/09_gait2354_scale_ik
if [ -d "$O" ]; then
  O=$(cd "$O" && pwd)
  printf 'subject subject01 {\n  mass = 72.6 kg\n  model = osim("%s/reference/subject01_simbody.osim")\n}\ncondition "walk" {\n  gravity = 1 g0\n  trials = motion_capture("%s/input/subject01_walk1.trc", ik = "%s/setup/subject01_Setup_IK.xml")\n}\n' \
    "$O" "$O" "$O" >"$T/g.study"
  out=$("$HYPOLOAD" check "$T/g.study" 2>&1); rc=$?
  cli=$("$HYPOLOAD" ik "$O/reference/subject01_simbody.osim" --markers "$O/input/subject01_walk1.trc" \
    --setup "$O/setup/subject01_Setup_IK.xml" -o "$T/w.mot" 2>&1)
  rms=$(echo "$out" | sed -n 's/.*IK of 73 frames (31 markers): marker error RMS \([0-9.]*\) mm, max \([0-9.]*\) mm.*/\1 \2/p')
  ref=$(echo "$cli" | sed -n 's/.*marker RMS mean \([0-9.e-]*\) m, worst \([0-9.e-]*\) m; largest error \([0-9.e-]*\) m.*/\1 \2 \3/p')
  [ $rc -eq 0 ] && [ -n "$rms" ] && [ -n "$ref" ] && awk -v a="$rms" -v b="$ref" 'BEGIN { split(a, x, " "); split(b, y, " ")
      exit !(x[1] >= 1e3 * y[1] - 0.01 && x[1] <= 1e3 * y[2] + 0.01 && (x[2] - 1e3 * y[3])^2 < 1e-4) }' &&
    ok "case 09: the study's IK (RMS $rms mm) is hypoload ik's ($ref m)" || bad "case 09: $rc $out / $cli"
else
  echo "SKIP: case 09 (the OpenSim oracle data are absent: $O)"
  [ $fail -eq 0 ] && exit 77
fi
exit $fail
