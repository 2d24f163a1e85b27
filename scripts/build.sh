#!/usr/bin/env bash
# Installs the Debian packages (scripts/install-deps.sh) and builds mocapseg in build/ (Release).
# Extra arguments go to the CMake configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build build -j"$(nproc)"
