#!/usr/bin/env python3
"""Bond installation gap for a packing: how many bonds each install_gap_m gives between grains
outside the 9 mm unbonded end zones, and the gap that gives the paper's 19,742 bonds.
  scripts/bond_gap.py samples/paper-pluviated.txt"""
import sys, math
from collections import defaultdict
f = sys.argv[1]
H = None; P = []
for line in open(f):
    if line.startswith('# H0'): H = float(line.split()[2]); continue
    if line.startswith('#') or not line.strip(): continue
    x, y, z, r = map(float, line.split()); P.append((x, y, z, r))
zone = 0.009
cell = 0.0045
grid = defaultdict(list)
for i, (x, y, z, r) in enumerate(P): grid[(int(x/cell), int(y/cell), int(z/cell))].append(i)
inzone = [not (p[2] < zone or p[2] > H - zone) for p in P]
gaps = []
for i, (x, y, z, r) in enumerate(P):
    if not inzone[i]: continue
    cx, cy, cz = int(x/cell), int(y/cell), int(z/cell)
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            for c in (-1, 0, 1):
                for j in grid.get((cx+a, cy+b, cz+c), []):
                    if j <= i or not inzone[j]: continue
                    q = P[j]
                    d = math.dist((x, y, z), q[:3]) - r - q[3]
                    if d < 3e-4: gaps.append(d)
gaps.sort()
nz = sum(inzone)
print("H0", H, "grains in bonded zone", nz, "share", nz / len(P))
for g in (0, 1e-5, 2e-5, 5e-5, 1e-4, 1.5e-4, 2e-4, 2.5e-4):
    n = sum(1 for d in gaps if d <= g)
    print("gap %.1e: %d bonds, %.2f per bonded grain" % (g, n, n / nz))
target = 19742
print("gap for 19742 bonds:", gaps[target - 1] if len(gaps) >= target else None)
