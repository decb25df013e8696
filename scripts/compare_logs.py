#!/usr/bin/env python3
"""Compares the run logs of two folders, log by log (RUN.db files of the same name): the events
(identical, the same rows in another order within a step, or different), the macro rows (the
largest relative difference of any value), the snapshots' particles, and the run-table keys that
differ (wall-clock times, versions and paths left out). The check that a refactoring changed no
result: the same scenes run before and after it.

    scripts/compare_logs.py BEFORE_DIR AFTER_DIR
"""
import os
import sqlite3
import sys

if len(sys.argv) != 3 or not all(os.path.isdir(d) for d in sys.argv[1:]):
    sys.exit("usage: compare_logs.py BEFORE_DIR AFTER_DIR (two folders of RUN.db files of the same names)")
a, b = sys.argv[1], sys.argv[2]
skip_keys = {'started_at', 'ended_at', 'wall_seconds', 'program_version', 'scene_path', 'scene'}
for name in sorted(os.listdir(a)):
    if not name.endswith('.db'): continue
    if not os.path.exists(f'{b}/{name}'):
        print(f'{name}: missing in {b}')
        continue
    A = sqlite3.connect(f'file:{a}/{name}?mode=ro', uri=True); B = sqlite3.connect(f'file:{b}/{name}?mode=ro', uri=True)
    cols = 'step, time, strain, kind, particle, other, x, y, z, radius, value, force, mass, mode'
    ea = A.execute(f'select {cols} from events order by id').fetchall()
    eb = B.execute(f'select {cols} from events order by id').fetchall()
    kinds = dict(A.execute('select kind, count(*) from events group by kind').fetchall())
    if ea == eb: ev = 'identical'
    elif sorted(ea, key=repr) == sorted(eb, key=repr):
        steps = {r[0] for r, s in zip(ea, eb) if r != s}
        ev = f'same rows; order differs within {len(steps)} steps'
    else: ev = f'DIFFER ({len(ea)} vs {len(eb)} rows)'
    ma = A.execute('select * from macro order by step').fetchall(); mb = B.execute('select * from macro order by step').fetchall()
    worst = 0.0
    if len(ma) != len(mb): mac = f'DIFFER: {len(ma)} vs {len(mb)} rows'
    else:
        for ra, rb in zip(ma, mb):
            for x, y in zip(ra, rb):
                if isinstance(x, float) and isinstance(y, float) and x != y:
                    worst = max(worst, abs(x - y) / max(abs(x), abs(y), 1e-300))
                elif x != y and not (x is None and y is None): worst = float('inf')
        mac = 'identical' if worst == 0 else f'max relative difference {worst:.3g}'
    sa = A.execute('select step, id, x, y, z, radius, status, fmax from snapshot_particles order by step, id').fetchall()
    sb = B.execute('select step, id, x, y, z, radius, status, fmax from snapshot_particles order by step, id').fetchall()
    snap = 'identical' if sa == sb else f'DIFFER ({len(sa)} vs {len(sb)} rows)'
    ka = dict(A.execute('select key, value from run').fetchall()); kb = dict(B.execute('select key, value from run').fetchall())
    kd = sorted(k for k in set(ka) | set(kb) if k not in skip_keys and ka.get(k) != kb.get(k))
    print(f'{name}: {len(ea)} events {kinds}; events {ev}; macro ({len(ma)} rows) {mac}; snapshots {snap}; run keys differing: {", ".join(f"{k}: {ka.get(k)!r} -> {kb.get(k)!r}" for k in kd) or "none"}')
