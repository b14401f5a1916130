#!/bin/bash
# Session 2026-12-18 (8th): the blob PSPH run of queue-blob-ffdabd3.sh stopped at t = 6.607
# (docs/validation.md, Blob), so lane A is now the SPH run alone, with the same frozen binary
# (out/full/bin/compare-ffdabd3, one thread, checkpoint every 10 min). When SPH and FSISPH
# (queue-blob-096a510.sh) have both finished, the three-way report is built with a `compare`
# of commit f3e27fe (out/full/bin/compare-f3e27fe), the first that reports a run that stopped
# (PSPH here) instead of refusing the comparison; --report-only runs no numerics, so this
# binary does not splice codes. Then a PSPH run with the gather density sum, with the f3e27fe
# binary from its start. Rerun this script in a later session to continue.
#   setsid nohup docs/results/full-runs/queue-blob-sph.sh > /dev/null 2>&1 &
#   echo 19 > /proc/<pid of compare-ffdabd3>/autogroup
cd /work/main
CB=out/full/bin/compare-ffdabd3
sets="--set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true}"
common="--threads 1 --schedule sequential $sets --resume"
echo "queue-blob-sph start $(date)" >> out/full/queue-a.log
if [ ! -f out/full/blob-1024/sph/summary.json ]; then
  nice -n 19 $CB scenes/blob.toml --out out/full/blob-1024 --formulations sph $common >> out/full/queue-a.log 2>&1
  echo "blob sph rc=$? $(date)" >> out/full/queue-a.log
fi
while [ ! -f out/full/blob-1024/fsisph/summary.json ] && pgrep -f "compare-096a510 scenes/blob.toml" > /dev/null; do sleep 60; done
if [ -f out/full/blob-1024/sph/summary.json ] && [ -f out/full/blob-1024/fsisph/summary.json ]; then
  out/full/bin/compare-f3e27fe scenes/blob.toml --out out/full/blob-1024 --schedule sequential $sets --report-only >> out/full/queue-a.log 2>&1
  echo "blob report rc=$? (1 = a formulation did not finish: PSPH) $(date)" >> out/full/queue-a.log
fi
# Then PSPH with the gather density sum (docs/psph.md: it kept the stripped blob particles
# cold at 512 x 128, where the scatter sum let them heat), in its own comparison directory.
if [ -f out/full/blob-1024/sph/summary.json ] && [ ! -f out/full/blob-1024-gather/psph/summary.json ]; then
  nice -n 19 out/full/bin/compare-f3e27fe scenes/blob.toml --out out/full/blob-1024-gather --formulations psph --set sph.density_sum=gather $common >> out/full/queue-a.log 2>&1
  echo "blob psph gather rc=$? $(date)" >> out/full/queue-a.log
fi
