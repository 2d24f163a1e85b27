#!/usr/bin/env python3
"""Where the offline segmenter misses on the spliced takes of scripts/splice-eval.sh.

Usage: python3 scripts/splice_misses.py SUITE [mocapseg segment flags]

For every splice (a truth boundary) that no found boundary matches within +-60 frames, prints
the behaviours on either side and their lengths, and which stage lost it: no candidate of the
detector within 60 frames, a candidate that verification or the minimum segment dropped, or a
pending region around it whose boundary was placed farther away. Then the found boundaries
that match no splice. Reads each take's truth (label a b c lines) next to the suite file.
"""
import collections
import json
import os
import subprocess
import sys

TOLERANCE = 60
CLI = os.path.join(os.path.dirname(__file__), '..', 'build', 'mocapseg')


def truth_segments(path):
    """(label, first frame, last frame) per segment of a 'label a b c' truth file."""
    segments, start = [], 0
    for line in open(path).read().split('\n')[1:]:
        fields = line.split()
        if len(fields) == 4:
            segments.append((fields[0], start, int(fields[2]) - 1))
            start = int(fields[2])
    return segments


def near(frame, frames):
    return any(abs(frame - f) <= TOLERANCE for f in frames)


def main():
    suite, flags = sys.argv[1], sys.argv[2:]
    folder = os.path.dirname(suite)
    stages, pairs, shortest_side, extra = collections.Counter(), collections.Counter(), [], []
    by_length = collections.Counter()  # (shorter piece under 3 s, missed) -> splices
    for line in open(suite):
        if line.startswith('#') or not line.strip():
            continue
        asf, amc, truth = (f if os.path.isabs(f) else os.path.join(folder, f) for f in line.split())
        segments = truth_segments(truth)
        result = json.loads(subprocess.run([CLI, 'segment', '--asf', asf, '--amc', amc] + flags,
                                           capture_output=True, text=True, check=True).stdout)
        found = [s['start'] for s in result['segments'][1:]]
        splices = [s[1] for s in segments[1:]]
        for k, splice in enumerate(splices):
            left, right = segments[k], segments[k + 1]
            short = min(left[2] - left[1], right[2] - right[1]) + 1 < 3 * 120
            by_length[(short, not near(splice, found))] += 1
            if near(splice, found):
                continue
            if near(splice, result['candidates']['angle'] + result['candidates']['distance']):
                stage = 'a candidate, dropped by verification or the minimum segment'
            elif any(a - TOLERANCE <= splice <= b + TOLERANCE for a, b in result['pending']):
                stage = 'a pending region, its boundary placed farther away'
            else:
                stage = 'no candidate'
            stages[stage] += 1
            pairs[(left[0], right[0])] += 1
            shortest_side.append(min(left[2] - left[1] + 1, right[2] - right[1] + 1))
        extra += [(os.path.basename(amc), f) for f in found if not near(f, splices)]
    print('missed splices: %d' % sum(stages.values()))
    for stage, count in stages.most_common():
        print('  %3d  %s' % (count, stage))
    if shortest_side:
        shortest_side.sort()
        print('  shorter neighbouring piece: %d to %d frames, median %d' % (
            shortest_side[0], shortest_side[-1], shortest_side[len(shortest_side) // 2]))
    print('  most missed: ' + ', '.join('%s -> %s %d' % (a, b, n) for (a, b), n in
                                        pairs.most_common(6)))
    for short, name in ((True, 'under'), (False, 'at least')):
        missed, total = by_length[(short, True)], by_length[(short, True)] + by_length[(short, False)]
        print('  splices next to a piece %s 3 s: %d, missed %d' % (name, total, missed))
    print('boundaries matching no splice: %d' % len(extra))


if __name__ == '__main__':
    main()
