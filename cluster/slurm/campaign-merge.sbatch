#!/bin/bash
# Merge of the shards of one ftarm campaign; submitted by cluster/slurm/submit.sh with
# --dependency=afterok on the shard array, so it runs only when every shard succeeded.
#SBATCH --job-name=ftarm-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%j.out
set -euo pipefail
: "${FTARM_BIN:?path of the xtask binary}" "${FTARM_OUT:?campaign folder}" "${FTARM_SHARDS:?number of shards}"
shards=()
for k in $(seq 1 "$FTARM_SHARDS"); do shards+=("$FTARM_OUT/shard-$k"); done
exec "$FTARM_BIN" campaign merge --out "$FTARM_OUT/merged" "${shards[@]}"
