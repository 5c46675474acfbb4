#!/usr/bin/env bash
# Fuzzes every reader's target until its coverage stops growing, and prints
# per target: executions, coverage (edges, features), corpus size, when
# coverage last grew, and what was found.
#   bench/fuzz_plateau.sh BUILD SECONDS [TARGET...]
# BUILD: a build folder configured with -DSOFTLAB_FUZZ=ON (scripts/test makes
# build-sanitize). Each target runs SECONDS from its seeds and regressions,
# two at a time (one per core); corpora and logs go to BUILD/fuzz-plateau/.
# A target whose edge count grew late in its run has not plateaued: run it
# again (it goes on from its corpus).
set -euo pipefail
build=$1 seconds=$2
shift 2
source_dir="$(cd "$(dirname "$0")/.." && pwd)"
fuzz_dir="$source_dir/tests/fuzz"
out="$build/fuzz-plateau"
mkdir -p "$out"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for binary in "$build"/tests/fuzz/fuzz_*; do
    name=$(basename "$binary")
    case "$name" in fuzz_replay_*) ;; *) targets+=("${name#fuzz_}") ;; esac
  done
fi

run() {
  local name=$1
  mkdir -p "$out/$name/corpus"
  local inputs=("$fuzz_dir/seeds/$name")
  [ -d "$fuzz_dir/regressions/$name" ] && inputs+=("$fuzz_dir/regressions/$name")
  # Targets with JSON seeds get the JSON dictionary, as in fuzz_run.
  compgen -G "$fuzz_dir/seeds/$name/*.json" > /dev/null && inputs=(-dict="$fuzz_dir/json.dict" "${inputs[@]}")
  "$build/tests/fuzz/fuzz_$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$out/$name/" "$out/$name/corpus" "${inputs[@]}" \
    > "$out/$name/log.txt" 2>&1 || true
}

# Two at a time.
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  run "${targets[i]}" &
  [ $((i + 1)) -lt ${#targets[@]} ] && run "${targets[i + 1]}" &
  wait
done

printf '%-16s %12s %8s %8s %8s %18s  %s\n' target executions edges features corpus "edges last grew" found
for name in "${targets[@]}"; do
  log="$out/$name/log.txt"
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}')
  last=$(grep -E '^#[0-9]+.*(NEW|REDUCE|pulse).*cov: ' "$log" | tail -1)
  edges=$(sed -n 's/.*cov: \([0-9]*\).*/\1/p' <<< "$last")
  features=$(sed -n 's/.*ft: \([0-9]*\).*/\1/p' <<< "$last")
  corpus=$(sed -n 's/.*corp: \([0-9]*\).*/\1/p' <<< "$last")
  # When the edge count last grew past what the loaded corpus reached
  # (INITED): libFuzzer's exec/s is executions so far over seconds so far, so
  # a line's time is its execution count over it.
  grown=$(grep -E '^#[0-9]+.*(INITED|NEW|REDUCE).*cov: ' "$log" | awk '
    { split($1, a, "#"); n = a[2]; rate = 0
      for (i = 1; i <= NF; ++i) { if ($i == "cov:") c = $(i + 1); if ($i == "exec/s:") rate = $(i + 1) }
      if ($2 == "INITED") best = c
      else if (c > best) { best = c; at = rate > 0 ? n / rate : 0; grew = 1 } }
    END { if (grew) printf "at %.0f s", at }')
  found=$(ls "$out/$name" | grep -E '^(crash|leak|timeout|oom|slow-unit)-' | tr '\n' ' ' || true)
  printf '%-16s %12s %8s %8s %8s %18s  %s\n' "$name" "${execs:-?}" "${edges:-?}" "${features:-?}" "${corpus:-?}" \
    "${grown:-not past its corpus}" "${found:-none}"
done
