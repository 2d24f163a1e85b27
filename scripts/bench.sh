#!/usr/bin/env bash
# Builds the benchmarks in Release (build-bench/) and runs the offline pipeline benchmark over
# the shared CMU takes. Extra arguments go to the benchmark program, e.g.
#   bash scripts/bench.sh --benchmark_filter='Segment/.*'
# Results are also written as JSON to build-bench/offline_bench.json.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

build=build-bench
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DMOCAPSEG_BUILD_TESTS=OFF
cmake --build "$build" --target offline_bench -j "$(nproc)"

# libbenchmark 1.7.x takes --benchmark_min_time as a plain number of seconds (1.8+ wants "0.5s").
"$build/bench/offline_bench" \
  --benchmark_min_time=0.5 \
  --benchmark_out="$build/offline_bench.json" --benchmark_out_format=json \
  "$@"
