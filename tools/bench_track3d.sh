#!/bin/sh
# tools/bench_track3d.sh: make bench-track3d's runs (mk/track3d.mk): each tracking solve with the
# BLAS the binary links (and, with REF = 1, again with the reference BLAS first on the library
# path), MUMPS's calls counted by the LD_PRELOAD shim COUNT (tests/bench/mumps_count.c), then the
# machine-readable lines of all runs. Usage:
#   bench_track3d.sh BENCH HYPOLOAD COUNT REF_DIRS LONG REF
# REF_DIRS: the reference BLAS and LAPACK folders joined by ':' (Debian's
# /usr/lib/<triplet>/blas:.../lapack). LONG = 1 adds the case 03 gait cycle at N = 50. The case 03
# runs track the lab's inverse dynamics, made first by HYPOLOAD id as make validate-gait3d makes it.
# The 3-D hop runs with the cowburn2024 protocol's limited-memory Hessian (the exact one stalls
# with its contact spheres, docs/TRACKING.md); the others with the exact one.
bench=$1 hypoload=$2 count=$3 refdir=$4 long=${5:-0} ref=${6:-0}
out=$(mktemp) || exit 1
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$out" "$tmp"' EXIT
oracle=${HYPOLOAD_ORACLE:-../shared/oracle}
c03=$oracle/03_joint_reaction_gait2392
if [ -d "$c03" ]; then
  "$hypoload" id "$c03/model/subject01_simbody_adjusted_StaticOp.osim" --coordinates "$c03/input/subject01_walk1_Kinematics.sto" \
    --loads "$c03/input/foot_floor_loads.xml" --filter 6 -o "$tmp/case03_id.sto" >/dev/null && CASE03_ID=$tmp/case03_id.sto
  export CASE03_ID
fi
run() { # the bench arguments
  for blas in linked reference; do
    [ $blas = reference ] && [ "$ref" != 1 ] && continue
    echo "== $* ($blas BLAS)"
    if [ $blas = reference ]; then
      [ -e "${refdir%%:*}/libblas.so.3" ] || { echo "no reference BLAS in $refdir: skipped"; continue; }
      LD_PRELOAD=$count LD_LIBRARY_PATH="$refdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" "$bench" "$@" 2>&1
    else
      LD_PRELOAD=$count "$bench" "$@" 2>&1
    fi | tee -a "$out"
  done
}
run hopper2d 0 0 50
run case01 0 0 50
run case03 0.6 1.0 20
# the 3-D hop: a synthetic hop's lab files when HOP3D_LAB names them (track3d_bench.c), else the
# planar hop mapped onto fullbody3d, whose sliding foot makes a slow solve: its first 50
# iterations only, for the cost of an iteration at 37 coordinates
if [ -n "$HOP3D_LAB" ]; then (TRACK_LBFGS=1; export TRACK_LBFGS; run hop3d 0 0 50)
else (TRACK_LBFGS=1 TRACK_MAXITER=${TRACK_MAXITER:-50}; export TRACK_LBFGS TRACK_MAXITER; run hop3d 0 0 50); fi
[ "$long" = 1 ] && run case03 0 0 50
echo "== summary"
grep -E '^(track3d|mumps_count) ' "$out"
grep -q '^SKIP' "$out" && grep '^SKIP' "$out" | sort -u
exit 0
