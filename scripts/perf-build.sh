#!/usr/bin/env bash
# Build the perf_step example twice, with the optional physics compiled out
# (--no-default-features) and in (default features), into target/perf-bin/perf_step-min and
# perf_step-full. Used by perf-features.sh and perf-instructions.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=target/perf-bin
mkdir -p "$BIN"
cargo build --release -p fsisph-runner --example perf_step --no-default-features
cp target/release/examples/perf_step "$BIN/perf_step-min"
cargo build --release -p fsisph-runner --example perf_step
cp target/release/examples/perf_step "$BIN/perf_step-full"
