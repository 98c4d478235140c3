#!/bin/bash
# Submits an ftarm detection campaign to Slurm: N shards as a job array, then the merge as a
# job that depends on the whole array. Prints the two job ids.
#
#   cluster/slurm/submit.sh --shards N --out DIR [--bin PATH] -- CAMPAIGN_OPTIONS…
#
# CAMPAIGN_OPTIONS are those of `xtask campaign` other than --out/--shard/--jobs, e.g.
#   --spec fixtures/campaigns/reference.json --robot fixtures/sirts.json
# Paths must be visible from the compute nodes (a shared file system); they are made absolute.
# Extra sbatch options (partition, account, time): the SBATCH_* environment variables.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shards="" out="" bin=""
while [ $# -gt 0 ]; do
    case "$1" in
        --shards) shards=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --bin) bin=$2; shift 2 ;;
        --) shift; break ;;
        *) echo "error: unknown option $1 (see the header of $0)" >&2; exit 2 ;;
    esac
done
case "$shards" in ''|*[!0-9]*|0) echo "error: --shards N (N >= 1) is required" >&2; exit 2 ;; esac
[ -n "$out" ] || { echo "error: --out DIR is required" >&2; exit 2; }
bin=${bin:-$here/../../target/release/xtask}
[ -x "$bin" ] || { echo "error: no binary at $bin (cargo build -p xtask --release, or --bin)" >&2; exit 2; }
abs() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
bin=$(abs "$bin"); out=$(abs "$out")
args=()
while [ $# -gt 0 ]; do
    case "$1" in
        --spec|--robot) args+=("$1" "$(abs "$2")"); shift 2 ;;
        *) args+=("$1"); shift ;;
    esac
done
mkdir -p "$out"
export FTARM_BIN=$bin FTARM_OUT=$out FTARM_SHARDS=$shards FTARM_ARGS="${args[*]:-}"
array=$(sbatch --parsable --array="1-$shards" --chdir="$out" --export=ALL "$here/campaign-shard.sbatch")
merge=$(sbatch --parsable --dependency="afterok:${array%%;*}" --kill-on-invalid-dep=yes \
    --chdir="$out" --export=ALL "$here/campaign-merge.sbatch")
echo "${array%%;*} ${merge%%;*}"
