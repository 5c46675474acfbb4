#!/usr/bin/env bash
# Many independent evolutions, one seed per array task, to compare settings
# fairly. Submit from the softlab folder:
#   sbatch --array=1-20 scripts/slurm/seeds.sbatch SWEEP_DIR [more softlab evolve flags]
# Task N evolves seed N into SWEEP_DIR/seed_N (resuming it if it exists).
# When all have finished, collect them with scripts/slurm/collect-seeds SWEEP_DIR.
# The script also runs without Slurm: SLURM_ARRAY_TASK_ID=3 scripts/slurm/seeds.sbatch DIR
#SBATCH --job-name=softlab-seeds
#SBATCH --array=1-20
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=softlab-seeds-%A_%a.out
# SOFTLAB names the executable (default build/cli/softlab).
set -euo pipefail
sweep_dir="${1:?usage: sbatch --array=1-N scripts/slurm/seeds.sbatch SWEEP_DIR [evolve flags]}"
shift
seed="${SLURM_ARRAY_TASK_ID:?SLURM_ARRAY_TASK_ID is not set (submit with sbatch --array)}"
run_dir="$sweep_dir/seed_$seed"
resume=()
[ -f "$run_dir/checkpoint.json" ] && resume=(--resume)
"${SOFTLAB:-build/cli/softlab}" evolve --seed "$seed" --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet -o "$run_dir" \
  "${resume[@]}" "$@"
