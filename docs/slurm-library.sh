#!/bin/bash
# Build the thesis's library (364 runs of the reduced distributed model) as a Slurm array job: task K of N builds
# shard K/N into its own folder (strided: the points at positions K-1, K-1+N, ... of the library's point list), and a
# job that depends on the array merges the shards into one library (runs copied byte for byte, library.parquet
# written). Every task screens the same space and so plans the same header; a task that is killed or times out
# is resumed by resubmitting it (same options, same folder): its finished runs are kept.
#
#   mkdir -p lib-shards && sbatch docs/slurm-library.sh   # the array (Slurm needs the log folder); then:
#   sphygmo library merge --out lib lib-shards/shard-*   # or submit the merge with --dependency=afterok:<array job id>
#
# Options must be the same in every task (and in a resume): a shard folder with other options is refused.
#SBATCH --job-name=sphygmo-library
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --time=12:00:00
#SBATCH --output=lib-shards/slurm-%A_%a.out

set -euo pipefail
mkdir -p lib-shards
sphygmo library build \
    --out "lib-shards/shard-$(printf %02d "$SLURM_ARRAY_TASK_ID")" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --threads "${SLURM_CPUS_PER_TASK:-1}"
# Add the physics and space options here, identically in every task, e.g.
#   --friction zielke --wall viscoelastic --tolerance 0.001 --grid 4

# The merge, as its own job after the array (exits non-zero, naming the missing points, if a shard is incomplete;
# --partial accepts that, and `sphygmo library build --out lib` with the same options then runs the rest):
#   sbatch --dependency=afterok:$ARRAY_JOB_ID --wrap "sphygmo library merge --out lib lib-shards/shard-*"
