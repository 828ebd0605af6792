#!/usr/bin/env bash
# Join the shards of a heliotwist sweep once every array task has succeeded (submit.sh makes this
# job depend on the array with --dependency=afterok).
#SBATCH --job-name=heliotwist-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=heliotwist-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT to the results folder}" "${SHARDS:?set SHARDS}"
HELIOTWIST=${HELIOTWIST:-heliotwist}
shards=()
for k in $(seq 1 "$SHARDS"); do shards+=("$OUT/shard-$k"); done
exec "$HELIOTWIST" sweep merge "${shards[@]}" --out "$OUT/merged"
