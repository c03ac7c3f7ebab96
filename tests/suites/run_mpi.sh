#!/bin/sh
# run_mpi.sh: `mpirun -n 3 hypoload-mpi run STUDY --mpi` writes the same cache entries and the
# same manifest (timings and run options aside) as a local run; jobs are spread over the 3 ranks.
set -u
: "${HYPOLOAD:=build/asan/hypoload}"
case "$HYPOLOAD" in /*) ;; *) HYPOLOAD="$PWD/$HYPOLOAD" ;; esac
MPIBIN="$(dirname "$HYPOLOAD")/hypoload-mpi"
if ! command -v mpirun >/dev/null || [ ! -x "$MPIBIN" ]; then
  echo "FAIL: needs mpirun (openmpi-bin) and $MPIBIN (make test builds it)"; exit 1
fi
export HYPOLOAD_STDLIB="$PWD/stdlib" OMPI_MCA_plm=isolated OMPI_MCA_btl=self,vader OMPI_MCA_mpi_warn_on_fork=0
# OpenMPI keeps some allocations until exit; LeakSanitizer would report them as leaks.
export ASAN_OPTIONS=detect_leaks=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
mkdir data models
echo '<OpenSimDocument/>' > models/m.osim
for g in 0.17 0.5 1; do for n in 1 2; do
  echo "motion $g $n" > data/hop_${g}g_$n.mot; echo "grf $g $n" > data/hop_${g}g_${n}_grf.mot
done; done
cat > s.study <<'EOS'
import "stdlib/protocols/cowburn2024" as paper
subject P01 {
  mass = 79.9 kg
  model = osim("models/m.osim")
}
for g in [0.17 g0, 0.5 g0, 1 g0] {
  let level = g / 1 g0
  condition "{level} g" {
    gravity = 1 g0
    support = vertical_force(on = "pelvis", size = (1 g0 - g) * P01.mass)
    trials = motion_files("data/hop_{level}g_*.mot", grf = "data/hop_{level}g_*_grf.mot")
  }
}
problem tracking extends paper.tracking {
  mesh = 10
}
EOS
"$HYPOLOAD" run s.study --executor=echo -j 2 --out local --quiet >local.txt 2>&1 || { echo "FAIL: local run"; cat local.txt; exit 1; }
allow=""; [ "$(id -u)" = 0 ] && allow="--allow-run-as-root"
timeout 120 mpirun $allow --oversubscribe -x HYPOLOAD_STDLIB -x ASAN_OPTIONS -n 3 "$MPIBIN" run s.study --mpi \
  --executor=echo --out mpi --quiet >mpi.txt 2>&1; rc=$?
[ $rc = 0 ] || { echo "FAIL: mpirun exit $rc"; tail -20 mpi.txt; exit 1; }
echo "ok: mpirun -n 3 hypoload-mpi run --mpi exits 0"
python3 - <<'PY'
import json, os, sys
bad = []
def check(c, what):
    print(("ok: " if c else "FAIL: ") + what)
    if not c: bad.append(what)
def load(d):
    m = json.load(open(d + "/manifest.json"))
    for j in m["jobs"]:
        j["record"].pop("elapsed_s")
    m.pop("options")
    return m
a, b = load("local"), load("mpi")
check(len(a["jobs"]) == 12 and a["summary"]["solved"] == 12, "local run: 12 jobs solved")
check(a == b, "manifests equal but for timings and run options")
ea = sorted(os.listdir("local/cache")); eb = sorted(os.listdir("mpi/cache"))
check(ea == eb and len(ea) == 12, "same 12 cache entries")
same = all(open("local/cache/%s/result.json" % h, "rb").read() == open("mpi/cache/%s/result.json" % h, "rb").read() for h in ea)
check(same, "every result file byte-identical")
opt = json.load(open("mpi/manifest.json"))["options"]
check(opt["mpi_ranks"] == 3, "manifest records 3 ranks")
sys.exit(1 if bad else 0)
PY
[ $? = 0 ] || exit 1
ranks=$(grep -o '^rank [0-9]*: \[' mpi.txt | sort -u | wc -l)
[ "$ranks" = 3 ] && echo "ok: jobs ran on all 3 ranks" || { echo "FAIL: jobs ran on $ranks ranks"; exit 1; }
