#!/usr/bin/env python3
"""Spliced takes: new labelled takes cut from the labelled CMU takes, for judging a setting on
more than three takes.

Each spliced take joins 4 to 6 pieces of one subject's labelled behaviours, in random order
(never the same behaviour twice in a row), each piece 1.5 to 8 s long and cut at a random place
inside its behaviour, 0.5 s away from the human boundaries (so no piece holds part of a natural
transition). Its truth is the splice points. The pieces are real motion, but the splices are
abrupt (a pose jump between two frames), and behaviours come in orders and lengths the three
takes do not have: a stress test of detection and of over-segmentation, not of boundary
placement inside a gradual transition.

Writes, into OUT: <name>.amc (the source AMC's header, then the pieces' frames renumbered from
1, their lines as CMU wrote them), <name>.txt (the splice points in truth format B) and
suite.txt (`ASF AMC TRUTH` lines for `mocapseg eval --suite`). Deterministic for a given seed.

usage: splice_takes.py DATA OUT [--per-take N] [--seed S]   (DATA: the shared data folder)
"""
import argparse
import os
import random

FRAMES_PER_LABEL = 12  # format A: one label per 12 frames (0.1 s at 120 fps)
MARGIN = 60            # frames kept away from each human boundary
SHORTEST, LONGEST = 180, 960  # piece length, frames (1.5 s, 8 s)

# Format A's label ids (the data README); format B wants words.
FORMAT_A_NAMES = {"1": "JumpJack", "2": "Jog", "3": "Squat", "4": "KneeRaise", "5": "ArmCircle",
                  "6": "Twist", "7": "SideReach", "8": "Box", "9": "UpDown",
                  "10": "ToeTouchOneHand", "11": "SideBend", "12": "ToeTouchTwoHands"}

# The labelled takes: AMC, its subject's ASF, its truth file (as in bench/takes.txt).
TAKES = [("13_30", "13"), ("14_14", "14"), ("86_01", "86")]


def read_truth(path):
    """Labelled segments [start, end) in 0-based frames, with their labels (format A or B)."""
    lines = [line.split() for line in open(path) if line.strip()]
    segments = []
    if len(lines[0]) == 2 and len(lines) > 1:  # format B: `subject trial`, then `label a b c`
        start = 0
        for label, _, end, _ in lines[1:]:
            segments.append((start, int(end), label))
            start = int(end)
        return segments
    labels = lines[0]  # format A: one label id per 12 frames
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            name = FORMAT_A_NAMES.get(labels[start], "Label" + labels[start])
            segments.append((start * FRAMES_PER_LABEL, i * FRAMES_PER_LABEL, name))
            start = i
    return segments


def read_amc(path):
    """The header lines and each frame's lines (without its number line), verbatim."""
    header, frames = [], []
    with open(path, newline="") as f:
        for line in f:
            if line.strip().isdigit():
                frames.append([])
            elif frames:
                frames[-1].append(line)
            else:
                header.append(line)
    return header, frames


def pick_pieces(segments, frames, rng):
    usable = []
    for start, end, label in segments:
        lo, hi = start + MARGIN, min(end, frames) - MARGIN
        if hi - lo >= SHORTEST:
            usable.append((lo, hi, label))
    pieces, last = [], None
    for _ in range(rng.randint(4, 6)):
        lo, hi, label = rng.choice([u for u in usable if u[2] != last])
        length = rng.randint(SHORTEST, min(LONGEST, hi - lo))
        first = rng.randint(lo, hi - length)
        pieces.append((first, first + length, label))
        last = label
    return pieces


def write_take(out, name, header, frames, pieces, subject):
    with open(os.path.join(out, name + ".amc"), "w", newline="") as f:
        f.writelines(header)
        number = 0
        for first, end, _ in pieces:
            for t in range(first, end):
                number += 1
                f.write("%d\r\n" % number)
                f.writelines(frames[t])
    with open(os.path.join(out, name + ".txt"), "w") as f:
        f.write("%s 99\n" % subject)  # format B header: subject, trial
        end = 0
        for first, stop, label in pieces:
            end += stop - first
            f.write("%s %d %d %d\n" % (label, end, end, end))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data")
    parser.add_argument("out")
    parser.add_argument("--per-take", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    os.makedirs(args.out, exist_ok=True)
    data = os.path.abspath(args.data)
    with open(os.path.join(args.out, "suite.txt"), "w") as suite:
        for take, subject in TAKES:
            header, frames = read_amc(os.path.join(data, "cmu", take + ".amc"))
            segments = read_truth(os.path.join(data, "truth", take + ".txt"))
            for k in range(args.per_take):
                name = "splice_%s_%02d" % (take, k)
                write_take(args.out, name, header, frames, pick_pieces(segments, len(frames), rng),
                           subject)
                suite.write("%s %s.amc %s.txt\n" % (os.path.join(data, "cmu", subject + ".asf"),
                                                     name, name))


if __name__ == "__main__":
    main()
