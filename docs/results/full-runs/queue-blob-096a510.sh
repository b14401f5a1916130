#!/bin/bash
# Session 2026-12-18 (6th), from 14:50 UTC: the blob FSISPH run restarted from t = 0 with a
# frozen release `compare` of commit 096a510 (out/full/bin/compare-096a510), whose
# fsisph-hllc preset has the linear gradient correction on. (The FSISPH run that
# queue-blob-ffdabd3.sh started at 13:59 was stopped at 8 %: its preset predates the
# change.) PSPH and SPH are unaffected by that commit and stay in queue-blob-ffdabd3.sh's lane.
# One thread, checkpoint every 10 min; rerun this script in a later session on the same run
# directory to continue it (compare --resume). Start detached at the lowest priority:
#   setsid nohup docs/results/full-runs/queue-blob-096a510.sh > /dev/null 2>&1 &
#   echo 19 > /proc/<its pid>/autogroup
cd /work/main
CB=out/full/bin/compare-096a510
common="--threads 1 --schedule sequential --set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true} --resume"
echo "queue-096a510 start $(date)" >> out/full/queue-c.log
nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations fsisph $common >> out/full/queue-c.log 2>&1
echo "blob fsisph rc=$? $(date)" >> out/full/queue-c.log
# The three-way report, once the other lane's PSPH and SPH runs have finished too.
while pgrep -f "compare-ffdabd3 scenes/blob.toml" > /dev/null; do sleep 60; done
if [ -f out/full/blob-1024/sph/summary.json ] && [ -f out/full/blob-1024/psph/summary.json ] && [ -f out/full/blob-1024/fsisph/summary.json ]; then
  $CB scenes/blob.toml --out out/full/blob-1024 --report-only >> out/full/queue-c.log 2>&1
  echo "blob report rc=$? $(date)" >> out/full/queue-c.log
fi
