#!/usr/bin/env bash
# The main job: install, build, replay the shared CMU take 13_30 at its real 120 fps through the
# live runtime (boundary events print as they happen, segment sidecars land in build/takes/), then
# score the offline segmenter on every labelled take.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
data=../shared/data
./build/mocapseg replay --asf $data/cmu/13.asf --amc $data/cmu/13_30.amc --speed 1 \
  --events build/takes/13_30.events.jsonl --out build/takes
./build/mocapseg segment --asf $data/cmu/13.asf --amc $data/cmu/13_30.amc \
  --truth $data/truth/13_30.txt --svg build/13_30.svg >/dev/null
./build/mocapseg eval --suite bench/takes.txt
echo "figure: build/13_30.svg; sidecars: build/takes/"
