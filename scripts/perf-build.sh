#!/usr/bin/env bash
# Build the perf_step example twice, with the optional physics compiled out
# (--no-default-features) and in (default features), into target/perf-bin/perf_step-min and
# perf_step-full. Used by perf-features.sh and perf-instructions.sh; PERF_BIN and
# CARGO_TARGET_DIR move the binaries and the build (perf-instructions.sh builds for generic
# x86-64 there, since valgrind cannot run the host-CPU build's AVX-512 code).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${PERF_BIN:-target/perf-bin}
T=${CARGO_TARGET_DIR:-target}
mkdir -p "$BIN"
cargo build --release -p fsisph-runner --example perf_step --no-default-features
cp "$T/release/examples/perf_step" "$BIN/perf_step-min"
cargo build --release -p fsisph-runner --example perf_step
cp "$T/release/examples/perf_step" "$BIN/perf_step-full"
