#!/usr/bin/env bash
# Installs, builds (warnings as errors) and runs every test, then each libFuzzer target briefly.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DMOCAPSEG_WERROR=ON
ctest --test-dir build --output-on-failure -j"$(nproc)"
bash scripts/fuzz.sh "${MOCAPSEG_FUZZ_SECONDS:-30}"
