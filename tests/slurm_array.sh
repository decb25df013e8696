#!/usr/bin/env bash
# The Slurm path for real (ctest: slurm_array, label "slurm"; `ctest -LE slurm` leaves it out):
# a single-node Slurm of Debian's munge and slurm-wlm (scripts/install-deps), started as root
# under WORK with its own config, key and free ports, runs the sweep.sbatch array that
# `dem-sim sweep --emit slurm` writes for a 2 x 2 study of the tiny scene. Each point's log must
# end as the local mode's does (events, macro rows, final state equal), a second submission must run none
# again, a task sent Slurm's TERM mid-run must stop and be resumed by the next submission to the
# end of an uninterrupted run, and dem-analyze --sweep must summarise the four as completed. Exit 77 (ctest: skipped) with the reason when no Slurm can run
# here (not installed, not root, a daemon that does not come up); the daemons it started are
# stopped by their pid files whatever happens.
#   tests/slurm_array.sh DEM_SIM DEM_ANALYZE SOURCE_DIR WORK
set -euo pipefail
sim=$1 analyze=$2 src=$3 work=$4
PATH=$PATH:/usr/sbin
skip() { echo "slurm_array: skipped: $*"; exit 77; }
fail() { echo "slurm_array: FAILED: $*" >&2; exit 1; }

for c in munged slurmctld slurmd sbatch sinfo scancel sqlite3 python3; do
  command -v "$c" >/dev/null || skip "$c not found (scripts/install-deps installs munge, slurmctld, slurmd, slurm-client)"
done
[ "$(id -u)" = 0 ] || skip "not root: slurmd starts a job as its user, which needs root"

rm -rf "$work"; mkdir -p "$work"/{munge,state,spool,log}
work=$(cd "$work" && pwd)
export SLURM_CONF=$work/slurm.conf

stop() {
  [ ! -f "$work/slurmctld.pid" ] || timeout 10 scancel --quiet --full --name=dem-sweep 2>/dev/null || true
  local f p
  for f in slurmd.pid slurmctld.pid munge/munged.pid; do
    [ -f "$work/$f" ] || continue
    p=$(cat "$work/$f"); kill "$p" 2>/dev/null || continue
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  done
}
trap stop EXIT
# The last lines of a daemon's log, for a skip's reason.
tail_of() { tr '\n' ' ' < <(tail -n 4 "$1" 2>/dev/null || true); }

# munge: its own key and socket, so that a system munged (or none) does not matter.
head -c 1024 /dev/urandom > "$work/munge/munge.key"; chmod 600 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed" ||
  skip "munged did not start: $(tail_of "$work/munge/munged.log")"

# Two free ports (a second Slurm of another test run on this machine keeps its own).
read -r ctld_port node_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
cat > "$SLURM_CONF" <<EOF
# A one-node cluster for tests/slurm_array.sh: no cgroups (proctrack/linuxproc, task/none), no
# accounting, everything under $work.
ClusterName=demtest$$
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$node_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/munge.socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || skip "slurmctld did not start: $(tail_of "$work/log/slurmctld.log")"
slurmd -f "$SLURM_CONF" || skip "slurmd did not start: $(tail_of "$work/log/slurmd.log")"
state=""
for _ in $(seq 60); do
  state=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || skip "the node is not idle after 30 s (state '$state'): slurmctld: $(tail_of "$work/log/slurmctld.log") slurmd: $(tail_of "$work/log/slurmd.log")"
echo "slurm_array: single-node Slurm up ($(sinfo -V), ports $ctld_port/$node_port)"

cat > "$work/study.toml" <<EOF
scene = "$src/tests/scenes/sweep-tiny.toml"
[vary]
crushing.strength_Pa = [3e7, 9e7]
seed = [5, 6]
EOF
"$sim" sweep "$work/study.toml" --out "$work/study" --emit slurm --jobs 2 --threads-per-run 1 >/dev/null
ids=(p000 p001 p002 p003)
export OMP_WAIT_POLICY=passive
# --wait: sbatch returns when every task has ended, with the highest exit status of them.
timeout 240 sbatch --wait --quiet --chdir="$work" "$work/study/sweep.sbatch" ||
  fail "the array did not end with status 0: $(cat "$work"/study/points/slurm-*.out 2>/dev/null | tail -n 5 | tr '\n' ' ')"

# The same study in the local mode, which the array's points must equal.
"$sim" sweep "$work/study.toml" --out "$work/local" --jobs 2 2>/dev/null
# What the physics decides: the events, the macro rows (but for step $2: an interrupted run keeps
# the row of the step it stopped at, docs/SCHEMA.md), the final checkpoint's state and the status.
outcome() {
  sqlite3 -readonly "$1" "SELECT group_concat(x, ';') FROM (SELECT step || ' ' || kind || ' ' || particle || ' ' || quote(value) AS x FROM events ORDER BY id);
                          SELECT group_concat(x, ';') FROM (SELECT step || ' ' || quote(stress_zz) AS x FROM macro WHERE step <> ${2:--1} ORDER BY step);
                          SELECT hex(state) FROM checkpoints ORDER BY step DESC LIMIT 1;
                          SELECT value FROM run WHERE key = 'status'"
}
for id in "${ids[@]}"; do
  p=$work/study/points/$id
  grep -q "^== $id on $host in " "$p/dem-sim.txt" || fail "$id: its task's line is not in dem-sim.txt"
  [ "$(sqlite3 -readonly "$p/run.db" "SELECT value FROM run WHERE key = 'status'")" = completed ] || fail "$id: not completed"
  [ ! -e "$p/run.db-wal" ] || fail "$id: a -wal was left beside the copied-back log"
  [ "$(outcome "$p/run.db")" = "$(outcome "$work/local/points/$id/run.db")" ] || fail "$id: the array's run differs from the local mode's"
done
[ "$(ls "$work"/study/points/slurm-*_*.out | wc -l)" = 4 ] || fail "not one Slurm output file per task: not run by Slurm"

# Submitted again (as after a time limit): every task finds its point completed and returns.
timeout 120 sbatch --wait --quiet --chdir="$work" "$work/study/sweep.sbatch" || fail "the second submission did not end with status 0"
for id in "${ids[@]}"; do
  grep -q "already; nothing to do" "$work/study/points/$id/dem-sim.txt" || fail "$id: run again by the second submission"
done

# Slurm's warning before a time limit (the script's --signal=B:TERM@120), sent by hand to a task
# mid-run: the run checkpoints and stops, its log is copied back from the node's scratch, and the
# array submitted again resumes it to the end an uninterrupted run reaches.
cat > "$work/slow.toml" <<EOF
scene = "$src/tests/scenes/sweep-tiny.toml"
[set]
loading.platen_velocity_m_s = 0.0005   # 315000 steps: seconds, not one
[vary]
seed = [5]
EOF
"$sim" sweep "$work/slow.toml" --out "$work/slow" --emit slurm --jobs 1 >/dev/null
mkdir -p "$work/node"
job=$(DEM_SCRATCH=$work/node sbatch --parsable --chdir="$work" "$work/slow/sweep.sbatch")
checkpoints=0
for _ in $(seq 300); do
  for db in "$work"/node/dem-sweep-p000.*/run.db; do
    [ -f "$db" ] && checkpoints=$(sqlite3 -readonly "$db" "SELECT count(*) FROM checkpoints" 2>/dev/null || echo 0)
  done
  [ "$checkpoints" -ge 3 ] && break
  sleep 0.2
done
[ "$checkpoints" -ge 3 ] || fail "the slow point's scratch log had no checkpoints after 60 s"
scancel --batch --signal=TERM "$job"
for _ in $(seq 300); do [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break; sleep 0.2; done
slow=$work/slow/points/p000/run.db
[ "$(sqlite3 -readonly "$slow" "SELECT value FROM run WHERE key = 'status'")" = "stopped: interrupted" ] ||
  fail "TERM: the point's copied-back log is not 'stopped: interrupted'"
[ -z "$(ls -A "$work/node")" ] || fail "TERM: the scratch copy was left on the node"
DEM_SCRATCH=$work/node timeout 120 sbatch --wait --quiet --chdir="$work" "$work/slow/sweep.sbatch" ||
  fail "the resubmitted slow point did not end with status 0"
stopped_at=$(sed -n 's/.*resumed from the checkpoint at step \([0-9]*\) .*/\1/p' "$work/slow/points/p000/dem-sim.txt")
[ -n "$stopped_at" ] || fail "TERM: not resumed"
"$sim" run "$work/slow/points/p000/scene.toml" --out "$work/slow-local.db" --threads 1 --quiet >/dev/null
[ "$(outcome "$slow" "$stopped_at")" = "$(outcome "$work/slow-local.db" "$stopped_at")" ] ||
  fail "TERM: the point resumed from step $stopped_at differs from an uninterrupted run"

"$analyze" --sweep "$work/study" --out "$work/results" --no-plots 2>/dev/null
db=$work/results/summary.db
[ "$(sqlite3 -readonly "$db" "SELECT count(*) FROM points WHERE \"run.status\" = 'completed'")" = 4 ] ||
  fail "summary.db: not 4 completed points"
for id in "${ids[@]}"; do
  crushes=$(sqlite3 -readonly "$work/study/points/$id/run.db" "SELECT count(*) FROM events WHERE kind = 'crush'")
  [ "$(sqlite3 -readonly "$db" "SELECT CAST(\"counts.crushes\" AS INTEGER) FROM points WHERE id = '$id'")" = "$crushes" ] ||
    fail "summary.db: $id's crush count is not its log's ($crushes)"
done
echo "slurm_array: 4 array tasks ran under Slurm, each log equal to the local mode's; submitted again, none ran twice;"
echo "slurm_array: a task sent TERM mid-run stopped, was resumed by the next submission and ended as an uninterrupted run; summary.db has the 4 completed"
