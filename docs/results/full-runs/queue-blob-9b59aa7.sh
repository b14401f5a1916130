#!/bin/bash
# Session 2026-12-19 (10th), from 21:15 UTC: the blob at 1024 x 256 for all three formulations
# from t = 0 with one frozen release `compare` of commit 9b59aa7 (out/full/bin/compare-9b59aa7;
# symmetric pair passes and the tiled particle order), so the three-way report compares runs of
# one code. Two lanes, one thread each, checkpoints every 10 min, lowest priority. Lane A runs
# FSISPH; lane B runs SPH, then PSPH (default settings; the 12-18 PSPH run stopped at 1.35 tau_KH),
# then builds the report once all three have a run directory. Rerun this script in a later
# session on the same out/ to continue (compare --resume picks up each run's checkpoint):
#   setsid nohup docs/results/full-runs/queue-blob-9b59aa7.sh > /dev/null 2>&1 &
cd /work/main
CB=out/full/bin/compare-9b59aa7
OUT=out/full/blob-1024-9b59aa7
sets="--set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true}"
common="--threads 1 --schedule sequential $sets --resume"
lane() {
  for f in "$@"; do
    if [ ! -f $OUT/$f/summary.json ] && [ ! -f $OUT/$f/error.txt ]; then
      echo "blob $f start $(date)" >> out/full/queue-9b59aa7.log
      nice -n 19 $CB scenes/blob.toml --out $OUT --formulations $f $common >> out/full/queue-9b59aa7-$f.log 2>&1
      echo "blob $f rc=$? $(date)" >> out/full/queue-9b59aa7.log
    fi
  done
}
lane fsisph &
lane sph psph
wait
$CB scenes/blob.toml --out $OUT $sets --report-only >> out/full/queue-9b59aa7.log 2>&1
echo "blob report rc=$? $(date)" >> out/full/queue-9b59aa7.log
