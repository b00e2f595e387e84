#!/usr/bin/env bash
# Stage 1 and the priors of a whole benchmark as a Slurm job array: task i of N runs
#   dul STEP --dataset ROOT --out OUT --shard i/N --jobs <its CPUs> [ARGS...]
# Shards are disjoint (place k, or image k, goes to shard k mod N), finished places are skipped
# when a task reruns, and every file is written atomically, so tasks need no coordination and a
# failed or preempted task is simply submitted again (sbatch --array=<its index> ...).
#
#   sbatch --array=0-63 scripts/slurm/stage1-array.sbatch render-dataset /data/University-1652 prompts
#   sbatch --array=0-63 scripts/slurm/stage1-array.sbatch priors /data/University-1652 priors
#   sbatch --array=0-15 scripts/slurm/stage1-array.sbatch render-dataset /data/SUES-200 prompts --format sues200
#
# ARGS go to dul as they are (--config CFG, --format sues200, dotted overrides). Outside Slurm the
# script runs one task from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (how it is tested).
# DUL names the executable (default: dul on PATH, else build/release/apps/dul beside the script;
# sbatch runs a spooled copy of the script, so under Slurm set DUL or put dul on PATH).
# The costs per place behind the sizes below: docs/scale-out.md.
#SBATCH --job-name=dul-stage1
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --time=04:00:00
#SBATCH --output=dul-%x-%A_%a.out
set -euo pipefail
if [[ $# -lt 3 || ( $1 != render-dataset && $1 != priors ) ]]; then
  echo "usage: sbatch --array=0-(N-1) $0 render-dataset|priors DATASET_ROOT OUT [ARGS...]" >&2
  exit 2
fi
step=$1 dataset=$2 out=$3
shift 3
i=${SLURM_ARRAY_TASK_ID:?not an array task (SLURM_ARRAY_TASK_ID is unset)}
# SLURM_ARRAY_TASK_COUNT counts the tasks of --array=0-(N-1); a sparse resubmission of some
# indices would shrink it, so the original N can be given as DUL_SHARDS.
n=${DUL_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT is unset (set DUL_SHARDS)}}
dul=${DUL:-$(command -v dul || echo "$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/build/release/apps/dul")}
jobs=${SLURM_CPUS_PER_TASK:-1}
echo "stage1-array: $step shard $i/$n on $(hostname) with $jobs CPUs" >&2
exec "$dul" "$step" --dataset "$dataset" --out "$out" --shard "$i/$n" --jobs "$jobs" "$@"
