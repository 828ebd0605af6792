#!/usr/bin/env bash
# Submit a heliotwist sweep to Slurm: an array job of SHARDS tasks, then a merge that runs only
# when every task succeeded. Prints both job ids.
#   deploy/slurm/submit.sh PLAN.toml OUT_DIR SHARDS [extra sbatch flags...]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
plan=$(realpath "$1"); out=$(realpath -m "$2"); shards=$3; shift 3
mkdir -p "$out"
array=$(sbatch --parsable --array=0-$((shards - 1)) --chdir="$out" \
  --export=ALL,PLAN="$plan",OUT="$out",SHARDS="$shards" "$@" "$here/sweep.sbatch")
merge=$(sbatch --parsable --dependency=afterok:"$array" --chdir="$out" \
  --export=ALL,OUT="$out",SHARDS="$shards" "$@" "$here/merge.sbatch")
echo "array job $array ($shards shards), merge job $merge -> $out/merged/results.csv"
