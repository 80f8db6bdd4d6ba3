#!/bin/bash
# A study's sweep as a Slurm job array: task K of N runs `--shard K/N`, and a
# merge job that depends on the whole array combines the partial results
# into the outputs an unsharded run writes (book: Running large sweeps).
#
# Submit from the workspace root, after `cargo build --release -p
# aphri-experiments` on a node of the cluster's architecture: the array,
# then the merge held until every task of the array has succeeded (afterok:
# a failed slice leaves the merge pending, never a short table), its log
# named slurm-aphri-sweep-merge-<job id>.out:
#
#   export STUDY=mismatch SHARDS=64
#   jid=$(sbatch --parsable --array=1-$SHARDS experiments/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,MERGE=1 \
#       --output=slurm-%x-merge-%j.out experiments/slurm/sweep.sbatch
#
# Each task asks for one CPU, which fits any node. For more, add
# --cpus-per-task=C to the array's sbatch (at most the CPUs of one node, as
# `sinfo -o "%n %c"` lists them: a request no node can meet stays pending,
# Reason=PartitionConfig, without an error); a node runs CPUs/C tasks at once.
#
# Without Slurm, the same script runs a slice by hand:
#   STUDY=envelope SHARDS=3 SLURM_ARRAY_TASK_ID=2 experiments/slurm/sweep.sbatch
#
# Environment (all optional but STUDY):
#   STUDY    the study binary: table1, envelope, weightings, mismatch, ...
#   SHARDS   N, the number of slices (default: the array's task count)
#   CONFIG   the settings file (default experiments/$STUDY.toml)
#   OUT      the output folder (default out/$STUDY)
#   FLAGS    extra flags for every task and the merge, e.g. --quick
#   BIN      the study's executable (default target/release/$STUDY)
#
# Each task uses the CPUs Slurm gives it (RAYON_NUM_THREADS follows
# --cpus-per-task); the results do not depend on the thread count.
#SBATCH --job-name=aphri-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%x-%A_%a.out

set -euo pipefail

: "${STUDY:?set STUDY to the study binary (table1, envelope, mismatch, ...)}"
SHARDS="${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}"
: "${SHARDS:?set SHARDS to N, the number of slices (the size of the array)}"
CONFIG="${CONFIG:-experiments/$STUDY.toml}"
OUT="${OUT:-out/$STUDY}"
FLAGS="${FLAGS:-}"
BIN="${BIN:-target/release/$STUDY}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"

if [[ ! -x "$BIN" ]]; then
    echo "sweep: $BIN is missing: build with cargo build --release -p aphri-experiments" >&2
    exit 2
fi

if [[ "${MERGE:-0}" == 1 ]]; then
    # The merge: every slice must be there, each once; merge refuses anything else.
    files=()
    for k in $(seq 1 "$SHARDS"); do
        files+=("$OUT/$STUDY.shard-$k-of-$SHARDS.json")
    done
    # shellcheck disable=SC2086
    exec "$BIN" --config "$CONFIG" --out "$OUT" $FLAGS merge "${files[@]}"
fi

K="${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N), or with MERGE=1}"
# shellcheck disable=SC2086
exec "$BIN" --config "$CONFIG" --out "$OUT" $FLAGS --shard "$K/$SHARDS"

