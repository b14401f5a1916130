#!/bin/bash
# The full-resolution paper runs (issue 6), one formulation at a time on 1 thread per lane,
# each checkpointing every 10 min; rerun this script in a later session to continue
# (compare --resume). Two lanes run side by side on the 2 cores:
#   lane 1: sharp KH 256² (PSPH, FSISPH; SPH was run first), then the water column's FSISPH;
#   lane 2: the blob 1024 × 256 (SPH, PSPH, FSISPH), then the water column's SPH.
# Each problem's three-way report is rebuilt (--report-only) when its last run finishes.
# Pair caches on (bitwise the same runs, 13-32 % less work). The sharp-KH SPH run was made
# without its cache (same bits).
#
# Binaries: the runs use frozen copies of the release `compare`, so that a resumed run
# continues bitwise whatever the working tree holds: the sharp KH uses compare-4bfe9e3
# (numerics of e96bc63); the blob and the water column use compare-254228c (the same SPH
# bits, the neighbour search picking the k-d tree for widely spread h; PSPH/FSISPH pair
# engine changed at round-off level, docs/results/README.md). A lane waits while a compare of
# its problem from an earlier invocation is still running.
cd /work/main
C=out/full/bin/compare-4bfe9e3
CB=out/full/bin/compare-254228c
common="--threads 1 --schedule sequential --set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true} --resume"
wait_for() { while pgrep -f -- "$1" > /dev/null; do sleep 30; done; }
# The water column's report once both of its runs have a summary (written at the end time).
wc_report() {
  if [ -f out/full/water-column-50/fsisph/summary.json ] && [ -f out/full/water-column-50/sph/summary.json ]; then
    $CB scenes/shock-water-column.toml --out out/full/water-column-50 --formulations fsisph,sph --report-only >> out/full/queue.log 2>&1
  fi
}
lane1() {
  wait_for "kh-sharp.toml --out out/full/kh-sharp-256"
  $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --formulations psph,fsisph $common >> out/full/queue.log 2>&1
  echo "kh-sharp rc=$? $(date)" >> out/full/queue.log
  $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --report-only >> out/full/queue.log 2>&1
  wait_for "shock-water-column.toml --out out/full/water-column-50 --formulations fsisph"
  $CB scenes/shock-water-column.toml --out out/full/water-column-50 --formulations fsisph $common >> out/full/queue.log 2>&1
  echo "water-column fsisph rc=$? $(date)" >> out/full/queue.log
  wc_report
}
lane2() {
  wait_for "blob.toml --out out/full/blob-1024"
  $CB scenes/blob.toml --out out/full/blob-1024 $common >> out/full/queue-blob.log 2>&1
  echo "blob rc=$? $(date)" >> out/full/queue-blob.log
  wait_for "shock-water-column.toml --out out/full/water-column-50 --formulations sph"
  $CB scenes/shock-water-column.toml --out out/full/water-column-50 --formulations sph $common >> out/full/queue-blob.log 2>&1
  echo "water-column sph rc=$? $(date)" >> out/full/queue-blob.log
  wc_report
}
echo "queue start $(date)" >> out/full/queue.log
lane1 &
lane2 &
wait
