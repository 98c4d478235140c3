#!/bin/bash
# One shard of an ftarm detection campaign, as one task of a Slurm job array.
# Submitted by cluster/slurm/submit.sh (which sets the array and the variables below); by hand:
#   sbatch --array=1-N --export=ALL,FTARM_BIN=…,FTARM_OUT=…,FTARM_SHARDS=N,FTARM_ARGS="…" campaign-shard.sbatch
# Each task needs only the binary, the robot file and the spec (paths visible on the node).
#SBATCH --job-name=ftarm-shard
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${FTARM_BIN:?path of the xtask binary}" "${FTARM_OUT:?campaign folder}" "${FTARM_SHARDS:?number of shards}"
k=${SLURM_ARRAY_TASK_ID:?run this as a job array task}
# --resume: a task that Slurm requeues after a node failure continues its shard.
resume=()
[ -e "$FTARM_OUT/shard-$k/runs.jsonl" ] && resume=(--resume)
# shellcheck disable=SC2086 # FTARM_ARGS is a list of campaign options
exec "$FTARM_BIN" campaign ${FTARM_ARGS:-} --shard "$k/$FTARM_SHARDS" \
    --out "$FTARM_OUT/shard-$k" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet "${resume[@]}"
