#!/usr/bin/env python3
"""Levels the top of a packing file: drops the grains whose centre lies above --top (m) and
writes the rest with H0 = the top of the highest remaining grain.

A rained bed's surface is rough: on samples/paper-pluviated.txt the solid fraction is 0.55-0.57
up to 65 mm, 0.50 in 65-68 mm and 0.10 above, so an end zone measured from a platen resting
on the highest grain holds far fewer grains at the top (760) than at the bottom (1197).

  scripts/level_sample.py samples/paper-pluviated.txt --top 0.066 --out samples/paper-pluviated-levelled.txt
"""
import argparse


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("packing")
    ap.add_argument("--top", type=float, required=True, help="drop grains whose centre z is above this [m]")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    grains = []
    for line in open(a.packing):
        if line.strip() and not line.startswith("#"):
            x, y, z, r = map(float, line.split()[:4])
            grains.append((x, y, z, r))
    kept = [g for g in grains if g[2] <= a.top]
    h0 = max(z + r for _, _, z, r in kept)
    with open(a.out, "w") as f:
        f.write("# H0 %.17g\n# x y z r  (m); levelled from %s: %d of %d grains kept (centre z <= %g m)\n" % (
            h0, a.packing, len(kept), len(grains), a.top))
        for g in kept:
            f.write("%.17g %.17g %.17g %.17g\n" % g)
    print("%s: %d grains kept, %d dropped, H0 %.6g m" % (a.out, len(kept), len(grains) - len(kept), h0))


if __name__ == "__main__":
    main()
