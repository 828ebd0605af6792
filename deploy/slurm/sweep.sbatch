#!/usr/bin/env bash
# One shard of a heliotwist sweep per array task. Submit with deploy/slurm/submit.sh, or by hand:
#   sbatch --array=0-$((SHARDS - 1)) --export=ALL,PLAN=plan.toml,OUT=results,SHARDS=$SHARDS \
#          deploy/slurm/sweep.sbatch
# Task i runs shard i+1 of SHARDS into $OUT/shard-$((i + 1)); a rerun of a task resumes it.
#SBATCH --job-name=heliotwist-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=heliotwist-sweep-%A_%a.out
set -euo pipefail
: "${PLAN:?set PLAN to the sweep plan}" "${OUT:?set OUT to the results folder}" "${SHARDS:?set SHARDS}"
HELIOTWIST=${HELIOTWIST:-heliotwist}
k=$((SLURM_ARRAY_TASK_ID + 1))
exec "$HELIOTWIST" sweep --plan "$PLAN" --out "$OUT/shard-$k" --shard "$k/$SHARDS" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}"
