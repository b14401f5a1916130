#!/bin/bash
# Session 2026-12-16 (4th): continue the blob PSPH/FSISPH runs of 13:05 UTC with the binary
# that started them (compare-4029940), nice 19 so the session's own work keeps priority.
cd /work/main
CB=out/full/bin/compare-4029940
common="--threads 1 --schedule sequential --set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true} --resume"
laneA() {
  nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations psph $common >> out/full/queue-a.log 2>&1
  echo "blob psph rc=$? $(date)" >> out/full/queue-a.log
}
laneB() {
  nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations fsisph $common >> out/full/queue-b.log 2>&1
  echo "blob fsisph rc=$? $(date)" >> out/full/queue-b.log
}
echo "queue3 start $(date)" >> out/full/queue-a.log
echo "queue3 start $(date)" >> out/full/queue-b.log
laneA &
laneB &
wait
