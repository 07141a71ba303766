#!/usr/bin/env python3
"""Checks a follow report (ftd-synth --report) of a performer who narrows one eye at a time:
the avatar narrows the same eye. Usage: wink_follows.py FOLLOW.json

Per frame, each face's eye asymmetry is (left - right) / (left + right) of the two eye
apertures dlib reads, less its value on the performer's rest frame (a portrait's eyes need not
match). On the frames where the performer's asymmetry moved by 0.12 or more (one eye clearly
narrower than the other, compared with rest), the avatar's must have moved the same way on at
least 80% of them, and the two series must correlate (r >= 0.6) over the clip.
"""
import json
import sys


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        report = json.load(f)
    series, rest = report["series"], report["rest_frame"]

    def asymmetry(who):
        left, right = series["eye_left"][who], series["eye_right"][who]
        a = [(l - r) / (l + r) if l + r > 0 else 0.0 for l, r in zip(left, right)]
        return [v - a[rest] for v in a]

    p, a = asymmetry("performer"), asymmetry("avatar")
    winks = [i for i, v in enumerate(p) if abs(v) >= 0.12]
    if len(winks) < 5:
        sys.exit(f"only {len(winks)} frames where one eye narrows: not a wink clip")
    same = sum(1 for i in winks if p[i] * a[i] > 0)
    n = len(p)
    mp, ma = sum(p) / n, sum(a) / n
    cov = sum((x - mp) * (y - ma) for x, y in zip(p, a))
    vp = sum((x - mp) ** 2 for x in p)
    va = sum((y - ma) ** 2 for y in a)
    r = cov / (vp * va) ** 0.5 if vp > 0 and va > 0 else 0.0
    print(f"{same} of {len(winks)} one-eyed frames narrow the same eye on the avatar; "
          f"asymmetry r = {r:.2f} over {n} frames")
    if same < 0.8 * len(winks) or r < 0.6:
        sys.exit("the avatar does not narrow the eye the performer narrows")
    print("wink follows")


main()
