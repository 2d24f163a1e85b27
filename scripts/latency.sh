#!/usr/bin/env bash
# Latency figures of the README: one 120-fps stream of 13_30 at real speed, then N concurrent
# streams, each a JSON report in build/latency/. Also the replay's duration at --speed 1 and max.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/mocapseg ] || bash scripts/build.sh
data=../shared/data/cmu
take=(--asf $data/13.asf --amc $data/13_30.amc)
mkdir -p build/latency
for n in ${MOCAPSEG_STREAMS:-1 2 4 8 16}; do
  ./build/mocapseg latency "${take[@]}" --speed 1 --streams "$n" --report "build/latency/streams-$n.json"
  python3 - "$n" <<'PY'
import json, sys
n = sys.argv[1]
r = json.load(open(f"build/latency/streams-{n}.json"))
f, p, e = r["frame_latency"], r["pacing_error"], r["event_latency"]
print(f"streams={n} frames={r['frames']} dropped={r['frames_dropped']} "
      f"frame p50/p99/p99.9/max us={f['p50_us']:.0f}/{f['p99_us']:.0f}/{f['p999_us']:.0f}/{f['max_us']:.0f} "
      f"pacing p50/p99/max us={p['p50_us']:.0f}/{p['p99_us']:.0f}/{p['max_us']:.0f} "
      f"event p50/max ms={e['p50_us']/1000:.1f}/{e['max_us']/1000:.1f} "
      f"replay={r['replay_seconds']:.3f}s (take {r['take_seconds']:.3f}s)")
PY
done
./build/mocapseg latency "${take[@]}" --speed max --report build/latency/speed-max.json
python3 - <<'PY'
import json
r = json.load(open("build/latency/speed-max.json"))
print(f"speed max: {r['frames']} frames processed in {r['processed_seconds']:.3f} s = "
      f"{r['take_seconds'] / r['processed_seconds']:.0f}x real time (whole command {r['wall_seconds']:.3f} s)")
PY
