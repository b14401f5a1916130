#!/bin/bash
# The full-resolution paper runs (issue 6), one formulation at a time on 1 thread per problem,
# each checkpointing every 10 min; rerun this script in a later session to continue
# (compare --resume). Two lanes run side by side on the 2 cores: the sharp KH then the water
# column in one, the blob in the other. Pair caches on (bitwise the same runs, 13-32 % less
# work). The sharp-KH SPH run was made without its cache (same bits), so that comparison runs
# psph,fsisph and rebuilds the three-way report at the end.
#
# Binaries: the runs use a frozen copy of the release `compare` (out/full/bin/compare-4bfe9e3,
# numerics of e96bc63), so that a resumed run continues bitwise whatever the working tree
# holds. The water column, started later, uses out/full/bin/compare-wc when that exists (a
# newer build; docs/results/README.md says which), else the frozen one. A lane waits while a
# compare of its problem from an earlier invocation is still running.
cd /work/main
C=out/full/bin/compare-4bfe9e3
CWC=out/full/bin/compare-wc
[ -x "$CWC" ] || CWC=$C
common="--threads 1 --schedule sequential --set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true} --resume"
wait_for() { while pgrep -f -- "$1" > /dev/null; do sleep 30; done; }
lane1() {
  wait_for "kh-sharp.toml --out out/full/kh-sharp-256"
  $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --formulations psph,fsisph $common >> out/full/queue.log 2>&1
  echo "kh-sharp rc=$? $(date)" >> out/full/queue.log
  $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --report-only >> out/full/queue.log 2>&1
  wait_for "shock-water-column.toml --out out/full/water-column-50"
  [ -x out/full/bin/compare-wc ] && CWC=out/full/bin/compare-wc
  echo "water-column with $CWC $(date)" >> out/full/queue.log
  $CWC scenes/shock-water-column.toml --out out/full/water-column-50 --formulations fsisph,sph $common >> out/full/queue.log 2>&1
  echo "water-column rc=$? $(date)" >> out/full/queue.log
}
lane2() {
  wait_for "blob.toml --out out/full/blob-1024"
  $C scenes/blob.toml --out out/full/blob-1024 $common >> out/full/queue-blob.log 2>&1
  echo "blob rc=$? $(date)" >> out/full/queue-blob.log
}
echo "queue start $(date)" >> out/full/queue.log
lane1 &
lane2 &
wait
