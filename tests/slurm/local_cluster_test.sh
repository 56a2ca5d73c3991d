#!/usr/bin/env bash
# `panicle3d batch --slurm` on a real single-node Slurm cluster started here: munged,
# slurmctld and slurmd from Debian's slurm-wlm on localhost, with their config, keys,
# state and logs in a temporary folder. Three tiny simulated plants go through a job
# array; `batch --collect` must then report all three done with clouds in place.
# Exits 77 (ctest: skipped) with the reason when the daemons cannot run on this machine.
#   usage: local_cluster_test.sh PANICLE3D_BINARY
set -euo pipefail
cli=$(realpath "$1")
skip() { echo "SKIPPED: $*" >&2; exit 77; }
for tool in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$tool" >/dev/null || skip "$tool not installed (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" -eq 0 ] || skip "slurmd needs root to start jobs as other users; run the suite as root"

work=$(mktemp -d /tmp/panicle3d-slurm-XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
dump_logs() { for f in "$work"/*.log; do echo "--- $f" >&2; tail -20 "$f" >&2 || true; done; }

# munge: its own key, socket and state, so an installed munged is not disturbed.
mkdir -m 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munged.log" --seed-file="$work/munge/munge.seed" \
  || { dump_logs; skip "munged did not start"; }
sleep 0.5
[ -f "$work/munge/munged.pid" ] && pids+=("$(cat "$work/munge/munged.pid")")

host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=panicle3dtest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/munge.socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=panicle3d Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -i || { dump_logs; skip "slurmctld did not start"; }
slurmd || { dump_logs; skip "slurmd did not start"; }
sleep 1
for f in slurmctld.pid slurmd.pid; do [ -f "$work/$f" ] && pids+=("$(cat "$work/$f")"); done
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^idle' && break
  sleep 0.5
done
sinfo -h -o %T 2>/dev/null | grep -qE '^idle' || { dump_logs; skip "the Slurm node did not become idle"; }

# Three tiny plants and a batch through the job array (at most 2 tasks at once).
for seed in 1 2 3; do
  "$cli" -q simulate --out "$work/plants/plant$seed" --views 12 --width 600 --height 400 --seed $seed \
    --min-tillers 2 --max-tillers 4 --no-truth-voxels
done
args=(--plants "$work/plants" --rig "$work/plants/plant1/truth/rig.yml" --panicle-masks-subdir masks/panicle
      --out "$work/out" --voxel-mm 4 --grid-dims 100,100,110 --grid-origin -200,-200,0 --seed-mm 12)
submitted=$("$cli" -q batch "${args[@]}" --slurm --array-limit 2 --partition panicle3d)
echo "$submitted"
job=$(echo "$submitted" | sed -n 's/^submitted job \([0-9]*\).*/\1/p')
[ -n "$job" ] || { echo "FAIL: no job id in: $submitted" >&2; exit 1; }
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$job" 2>/dev/null)" ] || { dump_logs; echo "FAIL: job $job still queued after 300 s" >&2; exit 1; }

"$cli" -q batch "${args[@]}" --collect
status=$(cut -d, -f2 "$work/out/summary.csv" | tail -n +2 | sort | uniq -c | tr -s ' ')
[ "$status" = " 3 done" ] || { cat "$work"/out/logs/slurm-*.out >&2 || true; dump_logs;
  echo "FAIL: expected 3 done plants, summary says: $status" >&2; exit 1; }
for plant in plant1 plant2 plant3; do
  for cloud in SRM SSRM PM SPM; do
    [ -s "$work/out/$plant/$cloud.ply" ] || { echo "FAIL: $plant/$cloud.ply missing" >&2; exit 1; }
  done
done
ls "$work/out/logs"/slurm-"$job"_*.out >/dev/null || { echo "FAIL: no array task logs" >&2; exit 1; }
echo "PASS: 3 plants through Slurm job $job"
