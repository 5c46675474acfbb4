#!/usr/bin/env bash
# softlab evolve across MPI ranks on this machine: evaluations per second
# with 1, 2 and 3 ranks (rank 0 runs the GA; with 2 or more ranks it only
# hands out work, so 3 ranks are 2 workers: oversubscribed beyond 2 cores),
# against threads without MPI; the message traffic, and rank 0's time per
# generation outside the workers' simulations (messaging, waiting, imbalance).
# Run from the softlab folder after building: bench/mpi_scaling.sh [POPULATION] [GENERATIONS]
set -euo pipefail
softlab="${SOFTLAB:-build/cli/softlab}"
population="${1:-40}"
generations="${2:-4}"
work="$(mktemp -d /tmp/softlab_mpi_bench_XXXXXX)"
root=()
[ "$(id -u)" -eq 0 ] && root=(--allow-run-as-root)
evolve=("$softlab" evolve --robot pneumatic --population "$population" --generations "$generations" --elites 10
        --seed 1 --quiet)
printf "%-34s %8s %9s %10s  %s\n" "setup" "wall (s)" "evals/s" "identical" "mpi traffic"
reference=""
run() {  # label, then the command
  local label="$1"; shift
  local dir="$work/$(echo "$label" | tr -c 'a-z0-9' _)"
  local start end out
  start=$(date +%s.%N)
  out="$("$@" -o "$dir" 2>&1)"
  end=$(date +%s.%N)
  local evaluations
  evaluations=$(echo "$out" | sed -n 's/.* \([0-9]*\) evaluations.*/\1/p' | head -1)
  local wall
  wall=$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')
  [ -z "$reference" ] && reference="$dir/hall_of_fame.json"
  local same=yes
  cmp -s "$reference" "$dir/hall_of_fame.json" || same=NO
  printf "%-34s %8.2f %9.2f %10s  %s\n" "$label" "$wall" "$(awk -v n="$evaluations" -v w="$wall" 'BEGIN { print n / w }')" "$same" \
    "$(echo "$out" | grep '^mpi:' | sed 's/^mpi: //')"
}
run "threads, 1" "${evolve[@]}" --threads 1
run "threads, 2" "${evolve[@]}" --threads 2
run "mpirun -np 1 (rank 0 alone, 1 thread)" mpirun "${root[@]}" --oversubscribe -np 1 "${evolve[@]}" --mpi --threads 1
run "mpirun -np 2 (1 worker)" mpirun "${root[@]}" --oversubscribe -np 2 "${evolve[@]}" --mpi --threads 1
run "mpirun -np 3 (2 workers)" mpirun "${root[@]}" --oversubscribe -np 3 "${evolve[@]}" --mpi --threads 1
run "mpirun -np 3, idle rank 0 yields" mpirun "${root[@]}" --oversubscribe --mca mpi_yield_when_idle 1 -np 3 \
  "${evolve[@]}" --mpi --threads 1
rm -rf "$work"
