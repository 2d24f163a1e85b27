#!/usr/bin/env bash
# The main job: install, build, segment the shared CMU take 13_30 and score it against its labels.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
data=../shared/data
./build/mocapseg segment --asf $data/cmu/13.asf --amc $data/cmu/13_30.amc \
  --truth $data/truth/13_30.txt --svg build/13_30.svg
./build/mocapseg eval --suite bench/takes.txt
echo "figure: build/13_30.svg"
