#!/usr/bin/env python3
"""An AMC take at 1/N of its capture rate: every Nth frame of IN (from the first), renumbered from
1, each frame's lines as written. The same motion as a capture at 120/N fps, for checking that
the segmenter cuts a take at the same times at any rate (`mocapseg segment --fps`).

usage: resample_amc.py IN.amc OUT.amc --every N
"""
import argparse

from splice_takes import read_amc


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("amc")
    parser.add_argument("out")
    parser.add_argument("--every", type=int, required=True)
    args = parser.parse_args()
    if args.every < 1:
        parser.error("--every must be at least 1")
    header, frames = read_amc(args.amc)
    with open(args.out, "w", newline="") as f:
        f.writelines(header)
        for number, lines in enumerate(frames[::args.every], start=1):
            f.write("%d\r\n" % number)
            f.writelines(lines)


if __name__ == "__main__":
    main()
