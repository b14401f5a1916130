#!/bin/bash
# The full-resolution paper runs (issue 6), one formulation at a time on 1 thread per problem,
# each checkpointing every 10 min; rerun this script in a later session to continue
# (compare --resume). Two lanes run side by side on the 2 cores: the sharp KH then the water
# column in one, the blob in the other. Pair caches on (bitwise the same runs, 13-32 % less
# work). The sharp-KH SPH run was made without its cache (same bits), so that comparison runs
# psph,fsisph and rebuilds the three-way report at the end.
cd /work/main
C=target/release/compare
common="--threads 1 --schedule sequential --set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true} --resume"
lane1() {
  $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --formulations psph,fsisph $common >> out/full/queue.log 2>&1
  echo "kh-sharp rc=$? $(date)" >> out/full/queue.log
  $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --report-only >> out/full/queue.log 2>&1
  $C scenes/shock-water-column.toml --out out/full/water-column-50 --formulations fsisph,sph $common >> out/full/queue.log 2>&1
  echo "water-column rc=$? $(date)" >> out/full/queue.log
}
lane2() {
  $C scenes/blob.toml --out out/full/blob-1024 $common >> out/full/queue-blob.log 2>&1
  echo "blob rc=$? $(date)" >> out/full/queue-blob.log
}
echo "queue start $(date)" >> out/full/queue.log
# Lane 1 may already be running (a compare of kh-sharp-256 in progress): then wait for it.
if pgrep -f "compare scenes/kh-sharp.toml --out out/full/kh-sharp-256" > /dev/null; then
  ( while pgrep -f "compare scenes/kh-sharp.toml --out out/full/kh-sharp-256" > /dev/null; do sleep 30; done
    $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --formulations psph,fsisph $common >> out/full/queue.log 2>&1
    $C scenes/kh-sharp.toml --out out/full/kh-sharp-256 --report-only >> out/full/queue.log 2>&1
    $C scenes/shock-water-column.toml --out out/full/water-column-50 --formulations fsisph,sph $common >> out/full/queue.log 2>&1 ) &
else
  lane1 &
fi
lane2 &
wait
