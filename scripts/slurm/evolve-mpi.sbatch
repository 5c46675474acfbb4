#!/usr/bin/env bash
# One large evolution on many cores: rank 0 runs the genetic algorithm and
# writes the run folder, every other rank evaluates genomes (a dynamic queue).
# Submit from the softlab folder:
#   sbatch scripts/slurm/evolve-mpi.sbatch RUN_DIR [more softlab evolve flags]
# Resubmitting with the same RUN_DIR resumes from its last checkpoint, with
# any number of tasks. Results equal a one-machine run with the same seed.
#SBATCH --job-name=softlab-evolve
#SBATCH --ntasks=64
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=softlab-evolve-%j.out
# SOFTLAB names the executable (default build/cli/softlab).
set -euo pipefail
run_dir="${1:?usage: sbatch scripts/slurm/evolve-mpi.sbatch RUN_DIR [evolve flags]}"
shift
resume=()
[ -f "$run_dir/checkpoint.json" ] && resume=(--resume)
# Open MPI's mpirun takes the task count and hosts from the Slurm allocation.
mpirun "${SOFTLAB:-build/cli/softlab}" evolve --mpi --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --population 200 --generations 150 -o "$run_dir" "${resume[@]}" "$@"
