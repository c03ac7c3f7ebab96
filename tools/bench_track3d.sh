#!/bin/sh
# tools/bench_track3d.sh: make bench-track3d's runs (mk/track3d.mk): each tracking solve with the
# BLAS the binary links and again with the reference BLAS first on the library path, then the
# machine-readable lines of all runs. Usage: bench_track3d.sh BENCH REF_DIRS LONG, REF_DIRS the
# reference BLAS and LAPACK folders joined by ':' (Debian's /usr/lib/<triplet>/blas:.../lapack).
bench=$1 refdir=$2 long=${3:-0}
out=$(mktemp) || exit 1
trap 'rm -f "$out"' EXIT
run() { # label, then the bench arguments
  for blas in linked reference; do
    echo "== $* ($blas BLAS)"
    if [ $blas = reference ]; then
      [ -e "${refdir%%:*}/libblas.so.3" ] || { echo "no reference BLAS in $refdir: skipped"; continue; }
      LD_LIBRARY_PATH="$refdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" "$bench" "$@"
    else
      "$bench" "$@"
    fi | tee -a "$out"
  done
}
run hopper2d 0 0 50
run case01 0 0 50
run case03 0.6 1.0 20
[ "$long" = 1 ] && run case03 0 0 50
echo "== summary"
grep '^track3d ' "$out"
grep -q '^SKIP' "$out" && grep '^SKIP' "$out" | sort -u
exit 0
