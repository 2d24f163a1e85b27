#!/usr/bin/env python3
"""Does the actor's travel say where a person cuts? A check of one cue the pose features lack.

Usage: python3 scripts/transition_travel.py [SUITE] [mocapseg segment flags]   (bench/takes.txt)

The segmenter's features are poses (angles and root-to-bone distances); where the root goes is
not among them. For every human boundary of every take in the suite this prints the root's
horizontal travel over the 1 s centred on each frame (metres), its median over the 3 s before
the cut and the 3 s after, the frame nearest the cut where the travel crosses halfway between
the two (only where they differ by at least 0.15 m), the human cut, and the nearest boundary
`mocapseg segment` finds. If a change of travel were the cue people cut at, the crossing would
sit at the human cut wherever the two behaviours travel differently.
"""
import bisect
import math
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CLI = os.path.join(HERE, '..', 'build', 'mocapseg')
FPS = 120
HALF_WINDOW = FPS // 2   # travel over the 1 s centred on a frame
SIDE = 3 * FPS           # the medians' 3 s either side of a cut
MIN_DIFFERENCE = 0.15    # metres per second: below this the two behaviours travel alike


def asf_scale(path):
    """Metres per AMC length unit: Acclaim stores lengths as inches times `length`."""
    for line in open(path, newline=None):
        fields = line.split()
        if len(fields) == 2 and fields[0] == 'length':
            return 0.0254 / float(fields[1])
    raise SystemExit('%s: no units length line' % path)


def root_positions(path):
    """(x, z) of the root per frame: the AMC root line's first and third values (TX TY TZ)."""
    positions = []
    for number, line in enumerate(open(path, newline=None), 1):
        fields = line.split()
        if fields and fields[0] == 'root':
            if len(fields) < 4:
                raise SystemExit('%s:%d: root line without a translation' % (path, number))
            positions.append((float(fields[1]), float(fields[3])))
    return positions


def truth_cuts(path):
    """(label before, label after, first frame after) per human boundary, 0-based frames."""
    lines = open(path, newline=None).read().split('\n')
    if len(lines[0].split()) == 2:  # format B: header, then 'label a b c' per segment
        rows = [line.split() for line in lines[1:] if len(line.split()) == 4]
        return [(rows[i][0], rows[i + 1][0], int(rows[i][2])) for i in range(len(rows) - 1)]
    labels = lines[0].split()  # format A: one label per 12 frames
    return [(labels[i - 1], labels[i], 12 * i) for i in range(1, len(labels))
            if labels[i] != labels[i - 1]]


def found_boundaries(asf, amc, flags):
    out = subprocess.run([CLI, 'segment', '--asf', asf, '--amc', amc, '--format', 'csv'] + flags,
                         check=True, capture_output=True, text=True).stdout
    return [int(row.split(',')[2]) for row in out.strip().split('\n')[2:]]


def travel_per_frame(positions, scale):
    last = len(positions) - 1
    travel = []
    for t in range(len(positions)):
        a, b = positions[max(t - HALF_WINDOW, 0)], positions[min(t + HALF_WINDOW, last)]
        travel.append(math.hypot(b[0] - a[0], b[1] - a[1]) * scale)
    return travel


def crossing_near(travel, cut, level, before_higher):
    """The frame nearest `cut`, within the 3 s either side, where travel crosses `level`."""
    best = None
    for t in range(max(cut - SIDE, 1), min(cut + SIDE, len(travel))):
        was_high, is_high = travel[t - 1] >= level, travel[t] >= level
        if was_high == before_higher and is_high != before_higher:
            if best is None or abs(t - cut) < abs(best - cut):
                best = t
    return best


def main():
    args = sys.argv[1:]
    suite = args.pop(0) if args and not args[0].startswith('-') else os.path.join(HERE, '..', 'bench', 'takes.txt')
    folder = os.path.dirname(os.path.abspath(suite))
    print('%-6s %-22s %5s %5s %5s %7s %7s %5s' %
          ('take', 'change', 'cut', 'found', 'd', 'before', 'after', 'cross'))
    for line in open(suite):
        if not line.strip() or line.startswith('#'):
            continue
        asf, amc, truth = (os.path.join(folder, f) for f in line.split())
        take = os.path.splitext(os.path.basename(amc))[0]
        travel = travel_per_frame(root_positions(amc), asf_scale(asf))
        found = found_boundaries(asf, amc, args)
        for before, after, cut in truth_cuts(truth):
            i = bisect.bisect_left(found, cut)
            nearest = min(found[max(i - 1, 0):i + 1], key=lambda b: abs(b - cut)) if found else None
            low = statistics.median(travel[max(cut - SIDE, 0):cut])
            high = statistics.median(travel[cut:cut + SIDE])
            cross = '-'
            if abs(high - low) >= MIN_DIFFERENCE:
                frame = crossing_near(travel, cut, (low + high) / 2, low > high)
                cross = '-' if frame is None else str(frame)
            print('%-6s %-22s %5d %5s %5s %7.2f %7.2f %5s' % (
                take, before + '>' + after, cut, '-' if nearest is None else nearest,
                '-' if nearest is None else nearest - cut, low, high, cross))


if __name__ == '__main__':
    main()
