#!/bin/sh
# fullbody3d_model.sh: the bundled 3-D model stdlib/models/fullbody3d.osim end to end with the
# project's tools: `hypoload inspect`, `hypoload id` of synthetic motions (a vertical bounce
# against M (g + a), a left-right symmetric motion against its mirror), `hypoload paths --fit`
# on the right leg (polynomial surrogates), and tools/gen_fullbody3d.py: its errors, a run on
# the oracle's gait2392 subject (case 03, skipped without the oracle) and, when
# HYPOLOAD_GAIT2392 names opensim-models' gait2392_thelen2003muscle.osim, the committed file is
# exactly its output.
set -u
fail=0
M=stdlib/models/fullbody3d.osim
t=${TMPDIR:-/tmp}/hl_fullbody3d_$$
mkdir -p "$t"
trap 'rm -rf "$t"' EXIT
ok() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
expect() { # description pattern (in $t/out)
  if grep -q -- "$2" "$t/out"; then ok "$1"; else bad "$1 (no '$2')"; fi
}

"$HYPOLOAD" inspect "$M" >"$t/out" 2>&1 && ok "inspect exits 0" || bad "inspect exit $?"
expect "no warnings" "^warnings (0)"
expect "total mass" "total mass 79.9000 kg"
expect "37 coordinates" "^coordinates (37)"
expect "80 muscles" "^muscles (80)"
expect "23 torque actuators" "^actuators (23 coordinate, 0 point/torque)"
expect "12 contact-sphere and 46 anatomical markers" "^markers (58)"
[ "$(grep -c '^  contact_sphere[1-6]_[rl] ' "$t/out")" -eq 12 ] && ok "12 contact-sphere markers" || bad "contact-sphere markers"
expect "a left ASIS marker" "^  LASI *on pelvis"
expect "a right heel marker" "^  RHEE *on calcn_r"
expect "left toe sphere" "contact_sphere6_l *on toes_l"
expect "knee is a CustomJoint" "knee_r *CustomJoint *femur_r -> tibia_r  \[knee_angle_r\]"
expect "shoulder" "acromial_l *CustomJoint *torso -> humerus_l  \[arm_flex_l arm_add_l arm_rot_l\]"

# ---- hypoload id: synthetic motions (200 Hz, 1 s, degrees) ----
ty0=$(sed -n '/<Coordinate name="pelvis_ty">/,/<\/Coordinate>/s/.*<default_value>\(.*\)<\/default_value>.*/\1/p' "$M")
cols=$(sed -n '/^coordinates (37)/,/^$/p' "$t/out" | awk '$2 ~ /^(rotational|translational|coupled)$/ { print $1 }')
[ "$(echo "$cols" | wc -l)" -eq 37 ] && ok "37 coordinate names" || bad "coordinate names from inspect"
motion() { # kind: bounce | mirror
  echo "$cols" | awk -v kind="$1" -v ty0="$ty0" '
    { c[NR] = $1 } END {
      pi = 3.14159265358979; n = 201
      printf "synthetic\nversion=1\nnRows=%d\nnColumns=%d\ninDegrees=yes\nendheader\ntime", n, NR + 1
      for (i = 1; i <= NR; i++) printf "\t%s", c[i]; printf "\n"
      for (k = 0; k < n; k++) {
        t = k / 200; printf "%.6f", t
        for (i = 1; i <= NR; i++) {
          v = 0; nm = c[i]; base = nm; sub(/_[rl]$/, "", base)
          if (nm == "pelvis_ty") v = ty0 + (kind == "bounce" ? 0.03 * sin(4 * pi * t) : 0.01 * sin(2 * pi * t))
          else if (kind == "mirror") {
            # every coordinate but the asymmetric pelvis and lumbar ones moves; left = right
            if (nm ~ /^pelvis_(list|rotation|tz)$/ || nm ~ /^lumbar_(bending|rotation)$/) v = 0
            else { h = 0; for (j = 1; j <= length(base); j++) h += j * index("abcdefghijklmnopqrstuvwxyz_", substr(base, j, 1))
                   v = (nm ~ /_tx$/ ? 0.2 * t : 10 + 15 * sin(2 * pi * (t + h / 97))) }
          }
          printf "\t%.10g", v
        }
        printf "\n"
      } }'
}
motion bounce >"$t/bounce.mot"
motion mirror >"$t/mirror.mot"
"$HYPOLOAD" id "$M" --coordinates "$t/bounce.mot" -o "$t/bounce.sto" >"$t/log" 2>&1 && ok "id of a vertical bounce" || { bad "id bounce"; cat "$t/log"; }
# pelvis_ty_force = M (g + a), a = -0.03 (4 pi)^2 sin(4 pi t): within 0.5 N inside the motion
awk -F'\t' 'BEGIN { pi = 3.14159265358979; worst = 0; n = 0 }
  $1 == "time" { for (i = 1; i <= NF; i++) { if ($i == "pelvis_ty_force") y = i; if ($i == "pelvis_tx_force") x = i }; next }
  y && $1 + 0 == $1 && $1 >= 0.1 && $1 <= 0.9 {
    a = -0.03 * (4 * pi) ^ 2 * sin(4 * pi * $1); d = $y - 79.9 * (9.81 + a); if (d < 0) d = -d
    if (d > worst) worst = d; e = $x; if (e < 0) e = -e; if (e > worst) worst = e; n++ }
  END { printf "bounce: %d rows, worst |pelvis_ty_force - M (g + a)|, |pelvis_tx_force| %.4f N\n", n, worst
        exit !(n > 100 && worst < 0.5) }' "$t/bounce.sto" && ok "bounce forces = M (g + a)" || bad "bounce forces"
"$HYPOLOAD" id "$M" --coordinates "$t/mirror.mot" -o "$t/mirror.sto" >"$t/log" 2>&1 && ok "id of a symmetric 37-coordinate motion" || { bad "id mirror"; cat "$t/log"; }
# every right generalized force equals its left twin; the asymmetric pelvis forces vanish
awk -F'\t' '
  $1 == "time" { for (i = 1; i <= NF; i++) col[$i] = i; nc = NF; next }
  nc && $1 + 0 == $1 { rows++
    for (name in col) {
      if (name ~ /_r_(moment|force)$/) { l = name; sub(/_r_/, "_l_", l); i = col[name]; j = col[l]
        if (!j) { print "no twin of " name; bad = 1; continue }
        d = $i - $j; if (d < 0) d = -d; s = ($i < 0 ? -$i : $i) + 1; if (d / s > worst) worst = d / s; pairs[name] = 1
        if ($i != 0) nonzero[name] = 1 }
      if (name ~ /^pelvis_(list|rotation)_moment$|^pelvis_tz_force$/) { d = $col[name]; if (d < 0) d = -d; if (d > asym) asym = d } } }
  END { np = 0; nz = 0; for (p in pairs) np++; for (p in nonzero) nz++
        printf "mirror: %d rows, %d right/left pairs (%d non-zero), worst relative mismatch %.2e, asymmetric pelvis loads %.2e\n", rows, np, nz, worst, asym
        exit !(!bad && rows > 150 && np == 14 && nz == 14 && worst < 1e-6 && asym < 1e-6) }' "$t/mirror.sto" && ok "right = left for a mirrored motion" || bad "mirror symmetry"

# ---- hypoload paths --fit on the right leg ----
"$HYPOLOAD" paths "$M" --fit hip_flexion_r,hip_adduction_r,hip_rotation_r,knee_angle_r,ankle_angle_r,subtalar_angle_r,mtp_angle_r \
  --samples 1000 --report "$t/fit.md" >"$t/log" 2>&1
rc=$?
[ $rc -eq 0 ] && ok "paths --fit exits 0" || { bad "paths --fit exit $rc"; cat "$t/log"; }
nfit=$(grep -c '^| [a-zA-Z0-9]*_r | ' "$t/fit.md")
nok=$(grep -c '^| [a-zA-Z0-9]*_r | .* | ok |$' "$t/fit.md")
echo "fit: $nfit right-leg muscles fitted, $nok within the 3 mm thresholds"
[ "$nfit" -eq 40 ] && [ "$nok" -ge 38 ] && ok "surrogates of the right leg" || { bad "surrogates"; cat "$t/fit.md"; }
grep -q '^| soleus_r | ankle_angle_r, subtalar_angle_r | ' "$t/fit.md" && grep -q '^| recfem_r | hip_flexion_r, hip_adduction_r, hip_rotation_r, knee_angle_r | ' "$t/fit.md" &&
  grep -q '^| soleus_l | none |' "$t/fit.md" && ok "spanned coordinates" || bad "spanned coordinates"

# ---- the generator ----
if command -v python3 >/dev/null 2>&1; then
  G=tools/gen_fullbody3d.py
  python3 $G stdlib/models/hopper2d.osim -o "$t/x.osim" >"$t/out" 2>&1
  [ $? -eq 1 ] && expect "generator refuses a non-gait2392 source" "joint 'back' is a WeldJoint" || bad "generator on hopper2d.osim"
  python3 $G "$t/none.osim" -o "$t/x.osim" >"$t/out" 2>&1
  [ $? -eq 1 ] && expect "generator: missing source" "none.osim" || bad "generator on a missing file"
  if [ -n "${HYPOLOAD_GAIT2392:-}" ]; then
    if python3 $G "$HYPOLOAD_GAIT2392" -o "$t/gen.osim" && cmp -s "$t/gen.osim" "$M"; then ok "generator reproduces $M"
    else bad "$G $HYPOLOAD_GAIT2392 differs from $M (re-run it and commit)"; fi
  else
    echo "skip: HYPOLOAD_GAIT2392 unset (opensim-models Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim): committed file not regenerated"
  fi
  O=${HYPOLOAD_ORACLE:-../shared/oracle}
  S=$O/03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp
  if [ -f "$S.osim" ] && [ -f "${S}_v40000.osim" ]; then
    python3 $G "$S.osim" -o "$t/x.osim" >"$t/out" 2>&1
    [ $? -eq 1 ] && expect "generator refuses a 2.x document" "OpenSim 4.0 document" || bad "generator on a 2.x file"
    python3 $G "${S}_v40000.osim" --source-mass 75.16 -o "$t/s01.osim" >"$t/log" 2>&1 &&
      "$HYPOLOAD" inspect "$t/s01.osim" >"$t/out" 2>&1 && ok "generator on the gait2392 subject of case 03" || { bad "generator on case 03's model"; cat "$t/log"; }
    expect "case 03 source: 37 coordinates" "^coordinates (37)"
    expect "case 03 source: 80 muscles" "^muscles (80)"
    expect "case 03 source: total mass" "total mass 79.9000 kg"
    expect "case 03 source: no warnings" "^warnings (0)"
  else
    echo "skip: the OpenSim oracle data are absent ($O): generator not run on case 03's model"
  fi
else
  echo "skip: python3 not found (generator checks)"
fi
exit $fail
