#!/bin/sh
# bench_lang.sh: the study-language benchmark (make bench-lang).
#
#   sh tools/bench_lang.sh HYPOLOAD WORKDIR
#
# Generates a 20,000-line study (tools/gen_bench_study.py) in WORKDIR, then times
# `hypoload check` (parse + evaluate + plan + text rendering) and `hypoload plan --json`
# (the same with JSON rendering) on it, RUNS times each (default 5), and prints the median
# wall time, the median CPU time (user + system) and the largest peak RSS (tools/bench_run.c:
# clock_gettime and wait4's rusage).
# Target: < 0.3 s and < 100 MB.
set -eu
bin=$1; work=$2; runs=${RUNS:-5}; lines=${LINES:-20000}
mkdir -p "$work"
${CC:-cc} -std=c11 -O2 -Wall -Wextra -Werror tools/bench_run.c -o "$work/bench_run"
python3 tools/gen_bench_study.py "$lines" > "$work/bench.study"
echo "study: $work/bench.study, $(wc -l < "$work/bench.study") lines, $(wc -c < "$work/bench.study") bytes"
"$bin" check "$work/bench.study" > "$work/check.out" 2> "$work/check.err" || {
  echo "bench-lang: the generated study does not check:"; head -n 20 "$work/check.err"; exit 1; }
echo "plan: $(grep -c . "$work/check.out") lines of check output"
for mode in check plan; do
  : > "$work/$mode.times"
  i=0
  while [ $i -lt "$runs" ]; do
    if [ $mode = check ]; then set -- "$bin" check "$work/bench.study"
    else set -- "$bin" plan "$work/bench.study" --json; fi
    "$work/bench_run" "$work/$mode.times" "$@"
    i=$((i + 1))
  done
  cpu=$(sort -n -k3 "$work/$mode.times" | awk '{ c[NR] = $3 } END { print c[int((NR + 1) / 2)] }')
  sort -n "$work/$mode.times" | awk -v mode="$mode" -v cpu="$cpu" '
    { t[NR] = $1; if ($2 > rss) rss = $2 }
    END { printf "%-6s median wall %.3f s (min %.3f, max %.3f), median cpu %.3f s, %d runs, peak RSS %.1f MB\n",
          mode, t[int((NR + 1) / 2)], t[1], t[NR], cpu, NR, rss / 1024 }'
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg) (wall time grows with the load; cpu time does not)"
