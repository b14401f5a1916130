#!/bin/bash
# Session 2026-12-18 (6th): the blob PSPH and FSISPH runs from t = 0 (the FSISPH lane was
# stopped at 14:42 UTC and superseded by queue-blob-096a510.sh: its preset predates the linear
# gradient correction) with a frozen release
# `compare` built from commit ffdabd3 (out/full/bin/compare-ffdabd3), one thread each,
# checkpointing every 10 min. Rerun this script in a later session on the same run directory
# to continue them (compare --resume); each lane then queues the SPH run's rerun (the SPH
# run of 2026-12-14 finished, but its run directory is gone, and the three-way report is
# built from the three run directories), then the three-way report.
# Start it detached and at the lowest priority, e.g.
#   setsid nohup docs/results/full-runs/queue-blob-ffdabd3.sh > /dev/null 2>&1 &
#   echo 19 > /proc/<its pid>/autogroup
cd /work/main
CB=out/full/bin/compare-ffdabd3
common="--threads 1 --schedule sequential --set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true} --resume"
laneA() {
  nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations psph $common >> out/full/queue-a.log 2>&1
  echo "blob psph rc=$? $(date)" >> out/full/queue-a.log
  nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations sph $common >> out/full/queue-a.log 2>&1
  echo "blob sph rc=$? $(date)" >> out/full/queue-a.log
}
laneB() {
  nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations fsisph $common >> out/full/queue-b.log 2>&1
  echo "blob fsisph rc=$? $(date)" >> out/full/queue-b.log
}
echo "queue-ffdabd3 start $(date)" >> out/full/queue-a.log
echo "queue-ffdabd3 start $(date)" >> out/full/queue-b.log
laneA &
laneB &
wait
if [ -f out/full/blob-1024/sph/summary.json ] && [ -f out/full/blob-1024/psph/summary.json ] && [ -f out/full/blob-1024/fsisph/summary.json ]; then
  $CB scenes/blob.toml --out out/full/blob-1024 --report-only >> out/full/queue-a.log 2>&1
  echo "blob report rc=$? $(date)" >> out/full/queue-a.log
fi
