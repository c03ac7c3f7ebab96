#!/bin/sh
# adapt.sh: `hypoload adapt` end to end — .sto input, prescription, errors, and the stdlib
# adaptation files agreeing with the C defaults.
set -u
fail=0
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }

# one synthetic hop of FORMULATION 8.6 with peak 0.45, as an OpenSim .sto (two columns summed)
awk 'BEGIN { n = 1001; pi = atan2(0, -1)
  printf "hop\nversion=1\nnRows=%d\nnColumns=3\ninDegrees=no\nendheader\ntime\tvas\trf\n", n
  for (i = 0; i < n; i++) { t = 0.5 * i / (n - 1); f = (t <= 0.3) ? 0.45 * sin(pi * t / 0.3) : 0
    printf "%.9f\t%.10f\t%.10f\n", t, 3000 * f, 1000 * f } }' > "$T/hop.sto"

out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column vas,rf --fmax 3000,1000 2>&1); rc=$?
[ $rc -eq 0 ] && ok "adapt on a .sto exits 0" || bad "adapt exit $rc: $out"
echo "$out" | grep -q 'repetitions      577\.0[0-9] ' && ok "577.04 repetitions (FORMULATION 8.6)" || bad "repetitions: $out"
echo "$out" | grep -q 'sets per session 17 sets of 12' && ok "17 sets per session" || bad "sets: $out"
echo "$out" | grep -q 'weekly volume    51 sets = 612 repetitions' && ok "weekly volume" || bad "weekly volume"
echo "$out" | grep -q '^feasibility      Feasible' && ok "feasibility line" || bad "feasibility"
echo "$out" | grep -q 'delta = 33.5799' && ok "calibrated delta" || bad "delta: $out"

# two hops of one condition: mean and SD; a window; flags override the defaults
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --force "$T/hop.sto" --column vas,rf --fmax 3000,1000 --tau 316.3175158905 --weeks 2 2>&1)
echo "$out" | grep -q '577\.0[0-9] +- 0\.00 (mean +- SD over 2 hops)' && ok "mean +- SD over hops" || bad "mean/sd: $out"
echo "$out" | grep -q 'sets per session 9 sets of 12, 3 sessions a week for 2 weeks' && ok "two-week horizon" || bad "weeks: $out"
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column vas --fmax 3000 --from 0 --to 0.3 --tau 316.3175158905 --program 17 2>&1)
echo "$out" | grep -q ' 0\.300s ' && ok "--from/--to window" || bad "window: $out"
echo "$out" | grep -q 'target reached' && ok "--program reaches the target" || bad "program: $out"

# one file with three hops of rising peak, split at touchdowns: three repetitions, mean +- SD
awk 'BEGIN { pi = atan2(0, -1); printf "time\tq\n"
  for (i = 0; i <= 3000; i++) { t = 1.5 * i / 3000; k = int(t / 0.5); c = t - 0.5 * k; pk = 0.45 + 0.05 * k
    f = (c <= 0.3) ? pk * sin(pi * c / 0.3) : 0; printf "%.9f\t%.10f\n", t, f } }' > "$T/three.sto"
out=$("$HYPOLOAD" adapt --force "$T/three.sto" --column q --touchdowns 0,0.5,1,1.5 --tau 316.3175158905 2>&1)
echo "$out" | grep -q 'three.sto \[0.5-1\] .* 461\.[45]' && echo "$out" | grep -q '473\.9[0-9] +- 97\.[45][0-9] (mean +- SD over 3 hops)' &&
  ok "--touchdowns splits a trial into hops" || bad "touchdowns: $out"

# the hop never exceeds the threshold: a clear answer, not a crash
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column rf --fmax 4000 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q 'never exceeds the threshold' && ok "sub-threshold hop" || bad "sub-threshold: $rc $out"

# barely above the threshold: more than max_reps needed, answered at once
awk 'BEGIN { n = 1001; pi = atan2(0, -1); printf "time\tq\n"
  for (i = 0; i < n; i++) { t = 0.5 * i / (n - 1); f = (t <= 0.3) ? 0.2001 * sin(pi * t / 0.3) : 0
    printf "%.9f\t%.10f\n", t, f } }' > "$T/tiny.sto"
out=$("$HYPOLOAD" adapt --force "$T/tiny.sto" --column q 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q 'more than 100000 repetitions' && ok "hopeless hop" || bad "hopeless: $rc $out"

# errors: exit 1 with the file, line and what was expected
printf 'time\tquadriceps\n0\t0.5\n0.1\tabc\n' > "$T/badnum.sto"
out=$("$HYPOLOAD" adapt --force "$T/badnum.sto" --column quadriceps 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "badnum.sto:3:5: malformed number 'abc' in column 'quadriceps'" && ok "bad number names file:line" || bad "bad number: $rc $out"
printf 'time\tquadriceps\n0\t0.5\n0.1\n' > "$T/short.sto"
out=$("$HYPOLOAD" adapt --force "$T/short.sto" --column quadriceps 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "short.sto:3:4: ragged row: 1 values, expected 2" && ok "short row" || bad "short row: $rc $out"
printf 'time\tquadriceps\n0\t0.5\n0\t0.6\n' > "$T/dup.sto"
out=$("$HYPOLOAD" adapt --force "$T/dup.sto" --column quadriceps 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "does not increase" && ok "repeated time" || bad "repeated time: $rc $out"
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column quadriceps 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "no column 'quadriceps' (columns: vas, rf)" && ok "missing column" || bad "missing column: $rc $out"
out=$("$HYPOLOAD" adapt --force "$T/none.sto" --column q 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "none.sto: cannot open" && ok "missing file" || bad "missing file: $rc $out"
: > "$T/empty.sto"
out=$("$HYPOLOAD" adapt --force "$T/empty.sto" --column q 2>&1); rc=$?
[ $rc -eq 1 ] && ok "empty file" || bad "empty file: $rc $out"
head -c 3000 /dev/urandom > "$T/noise.sto"
"$HYPOLOAD" adapt --force "$T/noise.sto" --column q >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] && ok "binary file" || bad "binary file: exit $rc"
for args in "--column q" "--force $T/hop.sto" "--force $T/hop.sto --column vas --tau -3" \
            "--force $T/hop.sto --column vas --frobnicate" "--force $T/hop.sto --column vas --weeks x" \
            "--force $T/hop.sto --column vas --law hill" "--force $T/hop.sto --column vas,rf --fmax 1" \
            "--force $T/hop.sto --column vas --target 150" "--force $T/hop.sto --column vas --from 1 --to 0" \
            "--force $T/hop.sto --column vas --touchdowns 0.3,0.1" "--force $T/hop.sto --column vas --touchdowns 0.1"; do
  # shellcheck disable=SC2086
  "$HYPOLOAD" adapt $args >/dev/null 2>&1; rc=$?
  [ $rc -eq 1 ] && ok "user error: $args" || bad "exit $rc for: $args"
done

# a real OpenSim curve: CMC quadriceps forces of the gait10dof18musc walk (one trial)
# (the oracle data beside the project; without them this case is skipped and the suite says so)
skipped=0
O=${HYPOLOAD_ORACLE:-../shared/oracle}/01_gait10dof18musc_walk/reference/CMC/walk_subject_Actuation_force.sto
if [ -r "$O" ]; then
  out=$("$HYPOLOAD" adapt --force "$O" --column rect_fem_r,vasti_r --fmax 1169,5000 --from 0.5 --to 1.6 2>&1); rc=$?
  [ $rc -eq 0 ] && echo "$out" | grep -q '^repetitions ' && ok "OpenSim CMC walking curve" || bad "CMC curve: $rc $out"
else
  echo "SKIP: OpenSim CMC walking curve ($O is absent)"; skipped=1
fi

# stdlib files carry the same numbers as the C defaults
S=stdlib/adaptation
grep -q '^  threshold = 0.2 ' $S/wisdom2015.study && grep -q '^  target = 3.37 %' $S/wisdom2015.study &&
grep -q '^  max_size = 2.0 ' $S/wisdom2015.study && grep -q '^  delta = 33.5798916775 ' $S/wisdom2015.study &&
grep -q '^  tau = 316.3175158905 s ' $S/wisdom2015.study && grep -q '^  reps_per_set = 12 ' $S/wisdom2015.study &&
grep -q '^  sessions_per_week = 3 ' $S/wisdom2015.study && grep -q '^  calibration.anchor_reps = 252 ' $S/wisdom2015.study &&
grep -q 'sessions = 2,  gain = 3.46 %, gain_abs = 5.0 cm^2' $S/defreitas2011.study &&
grep -q 'sessions = 24, gain = 9.60 %, gain_abs = 13.9 cm^2' $S/defreitas2011.study &&
  ok "stdlib numbers" || bad "stdlib numbers differ from the C defaults"
out=$("$HYPOLOAD" adapt --force "$T/hop.sto" --column vas,rf --fmax 3000,1000 2>&1)
echo "$out" | grep -q 'after  2 sessions: .*fact 3.4600 %); .*(fact 5.0 cm^2)' &&
echo "$out" | grep -q 'after 24 sessions: .*fact 9.6000 %); .*(fact 13.9 cm^2)' &&
echo "$out" | grep -q 'tau = 316.3[0-9]* s, delta = 33.5799, c_max = 2, F0 = 0.2, target = +3.37 %' &&
  ok "C defaults print the stdlib numbers" || bad "C defaults: $out"
[ $fail -eq 0 ] && [ $skipped -eq 1 ] && exit 77
exit $fail
