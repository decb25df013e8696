#!/usr/bin/env bash
# One scene in one process and on 1, 2, 3 and 4 MPI ranks (oversubscribed on any machine): every
# log must hold the same events, macro rows, snapshots and run keys, value for value (docs/MPI-PLAN.md:
# the log does not depend on the rank count). Registered by CMakeLists.txt when DEM_WITH_MPI is on.
#   [UNSTABLE_SAFETY=F] tests/mpi_ranks.sh DEM_SIM SCENE [MPIRUN_ARGS...]
# UNSTABLE_SAFETY: the time step's safety factor that makes the scene blow up (default 2.5).
set -euo pipefail
dem_sim=$1 scene=$2
shift 2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# mpirun refuses root (CI) and more ranks than cores unless told.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
"$dem_sim" run "$scene" --out "$dir/one-process.db" --threads 1 --quiet >/dev/null
# Each over an old log, with --force: only the root looks at the target (another rank once found
# the root's new log being written, stopped alone, and left the rest waiting).
for n in 1 2 3 4; do
  cp "$dir/one-process.db" "$dir/ranks-$n.db"
  timeout 120 mpirun -np "$n" "$@" "$dem_sim" run "$scene" --out "$dir/ranks-$n.db" --force --threads 1 --quiet >/dev/null
done
# A scene the ranks cannot take yet (gravity) is refused with exit 2 and a message naming it, by
# every rank at once: none is left waiting for the others.
status=0
{ cat "$scene"; printf '\n[gravity]\nacceleration_m_s2 = [0.0, 0.0, -9.81]\n'; } >"$dir/gravity.toml"
timeout 120 mpirun -np 2 "$@" "$dem_sim" run "$dir/gravity.toml" --out "$dir/refused.db" --threads 1 --quiet \
  2>"$dir/refused.err" || status=$?
if [ "$status" -ne 2 ] || ! grep -q "bonds and crushing so far.*has gravity" "$dir/refused.err"; then
  echo "a scene with gravity on 2 ranks: exit $status (wanted 2, with the refusal); stderr:"; cat "$dir/refused.err"; exit 1
fi
echo "a scene with gravity on 2 ranks: refused (exit 2)"
# A crushing scene with neighbour.local_updates is refused likewise: the ranks build the list at
# every crush, so they could not give the one process's log.
if grep -Eq '^mode = "(fragments|remove)"' "$scene"; then
  status=0
  timeout 120 mpirun -np 2 "$@" "$dem_sim" run "$scene" --out "$dir/refused-local.db" --threads 1 --quiet \
    --set neighbour.local_updates=true 2>"$dir/refused-local.err" || status=$?
  if [ "$status" -ne 2 ] || ! grep -q "neighbour.local_updates = true, and a run across MPI ranks" "$dir/refused-local.err"; then
    echo "local updates on 2 ranks: exit $status (wanted 2, with the refusal); stderr:"; cat "$dir/refused-local.err"; exit 1
  fi
  echo "local updates with crushing on 2 ranks: refused (exit 2)"
fi
# A log cut at its checkpoint of step 2000, as a kill leaves it (rows after it gone, status still
# running), resumed on another rank count: the one-process log cut and resumed on 3 ranks, the
# 4-rank log cut and resumed in one process and on 2 ranks.
cut() {
  cp "$1" "$2"
  sqlite3 "$2" "delete from macro where step > 2000; delete from checkpoints where step > 2000;
    delete from snapshot_particles where step > 2000; delete from snapshots where step > 2000;
    delete from events where step > 2000; update run set value = 'running' where key = 'status';
    delete from run where key in ('steps', 'neighbour_builds', 'ended_at', 'wall_seconds') or key like 'mpi_%';"
}
cut "$dir/one-process.db" "$dir/resumed-1-on-3.db"
timeout 120 mpirun -np 3 "$@" "$dem_sim" resume "$dir/resumed-1-on-3.db" --quiet >/dev/null 2>&1
cut "$dir/ranks-4.db" "$dir/resumed-4-on-1.db"
"$dem_sim" resume "$dir/resumed-4-on-1.db" --quiet >/dev/null 2>&1
cut "$dir/ranks-4.db" "$dir/resumed-4-on-2.db"
timeout 120 mpirun -np 2 "$@" "$dem_sim" resume "$dir/resumed-4-on-2.db" --quiet >/dev/null 2>&1
# A run that blows up (time step 2.5x the estimate, or UNSTABLE_SAFETY) stops at the same step with
# the same reason, decided on the whole world gathered to rank 0, as in one process.
unstable="--set timestep.safety_factor=${UNSTABLE_SAFETY:-2.5}"
"$dem_sim" run "$scene" --out "$dir/unstable-one-process.db" $unstable --threads 1 --quiet >/dev/null 2>&1 || true
timeout 120 mpirun -np 3 "$@" "$dem_sim" run "$scene" --out "$dir/unstable-ranks-3.db" $unstable --threads 1 --quiet \
  >/dev/null 2>&1 || true
python3 - "$dir" <<'PY'
import sqlite3, sys
d = sys.argv[1]
tables = {
    'events': 'select * from events order by id',
    'macro': 'select * from macro order by step',
    'snapshots': 'select * from snapshots order by step',
    'snapshot_particles': 'select * from snapshot_particles order by step, id',
    'snapshot_bonds': 'select * from snapshot_bonds order by step, a, b',
}
# Wall-clock keys, the rank count and the ranks' traffic, and a resume's own keys differ by design.
skip = {'started_at', 'ended_at', 'wall_seconds', 'ranks', 'resumes', 'resumed_from_step', 'resumed_at', 'resumed_ranks'}
def read(name):
    db = sqlite3.connect(f'file:{d}/{name}?mode=ro', uri=True)
    out = {t: db.execute(q).fetchall() for t, q in tables.items()}
    out['run'] = sorted(r for r in db.execute('select key, value from run') if r[0] not in skip and not r[0].startswith('mpi_'))
    return out
ref = read('one-process.db')
assert ref['run'] and dict(ref['run'])['status'] == 'completed', 'the one-process run did not complete'
assert len(ref['macro']) > 10 and len(ref['snapshot_particles']) > 1000, 'the scene logged too little to compare'
if 'bonds_installed' in dict(ref['run']):  # a bonded scene: bonds break, on both sides of the cuts
    breaks = sum(1 for e in ref['events'] if 'bond_break' in e)
    assert breaks > 10 and len(ref['snapshot_bonds']) > 1000, f'the bonded scene broke {breaks} bonds: too few to compare'
if 'crushing_mode' in dict(ref['run']):  # a crushing scene: grains crush, and their fragments go in
    crushes = sum(1 for e in ref['events'] if 'crush' in e)
    assert crushes > 20, f'the crushing scene crushed {crushes} grains: too few to compare'
unstable = read('unstable-one-process.db')
assert dict(unstable['run'])['status'].startswith('stopped: unstable'), 'the unstable run did not stop as unstable'
failed = False
runs = {f'{n} ranks': f'ranks-{n}.db' for n in (1, 2, 3, 4)}
runs.update({'resumed from one process on 3 ranks': 'resumed-1-on-3.db',
             'resumed from 4 ranks in one process': 'resumed-4-on-1.db',
             'resumed from 4 ranks on 2 ranks': 'resumed-4-on-2.db'})
runs = {n: (name, ref) for n, name in runs.items()}
runs['an unstable run on 3 ranks'] = ('unstable-ranks-3.db', unstable)
for n, (name, ref) in runs.items():
    got = read(name)
    for t in ref:
        if got[t] != ref[t]:
            first = next((k for k, (a, b) in enumerate(zip(ref[t], got[t])) if a != b), min(len(ref[t]), len(got[t])))
            print(f'{n}: {t} differs from one process ({len(got[t])} rows against {len(ref[t])}; first at row {first}: '
                  f'{got[t][first] if first < len(got[t]) else None} against {ref[t][first] if first < len(ref[t]) else None})')
            failed = True
    if not failed: print(f'{n}: the same log as one process ({len(got["macro"])} macro rows, {len(got["snapshot_particles"])} snapshot particles)')
sys.exit(1 if failed else 0)
PY
