#!/usr/bin/env python3
"""How soon a live take's clips are on disk: replays a take at its capture rate
(`mocapseg replay --clips`) and watches the clip folder every 10 ms. For each clip of the final
segmentation but the last (which only the take's end closes), it reports the delay from the end
of its segment (its last frame's capture time, from the replay's first frame) to the moment a
clip of that number first appeared in the folder and the moment its final version did, and how
many times each clip was written.

Usage: python3 scripts/clip-delay.py --asf A.asf --amc T.amc [--speed S] [other replay flags]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

FPS = 120.0


def main(argv):
    speed = 1.0
    if "--speed" in argv:
        speed = float(argv[argv.index("--speed") + 1])
    else:
        argv = argv + ["--speed", "1"]
    cli = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "mocapseg")
    with tempfile.TemporaryDirectory() as folder:
        replay = subprocess.Popen([cli, "replay", *argv, "--clips", folder],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # The take starts with the replay's first frame; the first stderr line says so.
        started_line = replay.stderr.readline()
        started = time.monotonic()
        if "started" not in started_line:
            sys.exit("clip-delay: replay did not start: " + started_line + replay.stderr.read())
        seen = {}  # clip name -> (mtime_ns, monotonic time it was seen with that mtime)
        writes = {}
        first = {}  # clip name -> when a clip of that name first appeared
        while replay.poll() is None:
            for name in os.listdir(folder):
                if name.endswith(".partial"):
                    continue
                try:
                    mtime = os.stat(os.path.join(folder, name)).st_mtime_ns
                except FileNotFoundError:
                    continue
                if seen.get(name, (None,))[0] != mtime:
                    seen[name] = (mtime, time.monotonic() - started)
                    writes[name] = writes.get(name, 0) + 1
                    first.setdefault(name, seen[name][1])
            time.sleep(0.01)
        out, err = replay.communicate()
        if replay.returncode != 0:
            sys.exit("clip-delay: replay failed:\n" + err)
        end = json.loads(out.strip().splitlines()[-1])
        segments = end["segments"]
        firsts, finals = [], []
        for k, segment in enumerate(segments[:-1]):
            name = next(n for n in seen if n.split(".segment-")[1].split(".")[0] == str(k))
            closed = (segment["end"] + 1) / FPS / speed
            firsts.append((first[name] - closed) * speed)
            finals.append((seen[name][1] - closed) * speed)
            print("clip %d: frames %d-%d, first on disk %.2f s and final %.2f s after its last "
                  "frame, written %d time(s)" % (k, segment["start"], segment["end"], firsts[-1],
                                                 finals[-1], writes[name]))
        if finals:
            print("median first %.2f s, final %.2f s; max final %.2f s (capture time; the take "
                  "ran at --speed %g)" % (statistics.median(firsts), statistics.median(finals),
                                          max(finals), speed))

if __name__ == "__main__":
    main(sys.argv[1:])
