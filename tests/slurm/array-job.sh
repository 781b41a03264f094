#!/usr/bin/env bash
# Runs sharded generation on a real Slurm: starts a single-node Slurm (Debian's slurm-wlm and
# munge) on this machine with all its state in a temporary folder, writes a three-scene
# synthetic root, submits `generate` as an array job of 3 tasks (each task reads its shard
# from SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT), waits, merges, and compares every file
# with a single run. Stops its daemons on exit. Needs root (slurmd runs jobs as root here).
#
# usage: tests/slurm/array-job.sh [OCC3D_STUDIO_BINARY]     (default target/release/occ3d-studio)
# Exit 0: identical; 1: different or Slurm failed; 3: Slurm or munge not installed.
set -euo pipefail
studio=$(realpath "${1:-target/release/occ3d-studio}")
for tool in slurmctld slurmd sbatch munged pgrep; do
    command -v "$tool" >/dev/null || { echo "skip: $tool not installed (apt-get install slurm-wlm munge procps)"; exit 3; }
done
work=$(mktemp -d /tmp/occ3d-slurm.XXXXXX)
stop() {
    local daemons=()
    for f in "$work"/slurm/*.pid "$work"/munge/munged.pid; do [ -f "$f" ] && daemons+=("$(cat "$f")"); done
    for p in "${daemons[@]}"; do kill "$p" 2>/dev/null || true; done
    # The daemons are not children of this shell: poll until they have exited, so that none
    # still writes its state while the folder is removed.
    for _ in $(seq 50); do
        local alive=0
        for p in "${daemons[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        [ "$alive" = 0 ] && break
        sleep 0.2
    done
}
trap stop EXIT

[ "$(id -u)" = 0 ] || { echo "skip: needs root (slurmd runs the jobs as root here)"; exit 3; }

# munge of our own: its key, socket, pid and logs under $work, so that it neither needs nor
# disturbs a munged of the system, and stopping it stops exactly this one.
mkdir -p "$work/slurm"/{state,spool,log} "$work/munge"
chmod 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/socket" \
    --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/seed" \
    --log-file="$work/munge/munged.log"
for _ in $(seq 50); do [ -S "$work/munge/socket" ] && break; sleep 0.1; done
[ -S "$work/munge/socket" ] || { echo "munged did not start:"; cat "$work/munge/munged.log"; exit 1; }

# Slurm: the node is this host (Slurm insists on the hostname); no cgroups in a container, so
# Linux process tracking and no task plugin; ports of its own so a system Slurm is not touched.
host=$(hostname)
conf="$work/slurm/slurm.conf"
cat > "$conf" <<CONF
ClusterName=occ3d-test
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
StateSaveLocation=$work/slurm/state
SlurmdSpoolDir=$work/slurm/spool
SlurmctldPidFile=$work/slurm/slurmctld.pid
SlurmdPidFile=$work/slurm/slurmd.pid
SlurmctldLogFile=$work/slurm/log/slurmctld.log
SlurmdLogFile=$work/slurm/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) RealMemory=$(( $(awk '/MemTotal/{print int($2/1024)}' /proc/meminfo) / 2 )) State=UNKNOWN
PartitionName=occ3d Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$conf
slurmctld -f "$conf"
slurmd -f "$conf"
# A minute at most for the node to come up idle, each sinfo bounded on its own (one asking a
# dead controller waits for it). A controller that died (another Slurm on its ports, say; it
# removes its pid file on the way out) is reported at once rather than waited on.
idle() { timeout 5 sinfo -h -o %T 2>/dev/null | grep -qx idle; }
deadline=$(( $(date +%s) + 60 ))
until idle; do
    if ! pgrep -f "slurmctld -f $conf" >/dev/null || [ "$(date +%s)" -ge "$deadline" ]; then
        echo "slurm did not come up:"; tail -n 20 "$work"/slurm/log/*.log; exit 1
    fi
    sleep 1
done
echo "slurm up: $(sinfo -h -o '%P %N %c CPUs %T')"

# The data: three small synthetic scenes in one dataroot, and a single run to compare with.
"$studio" synth --out "$work/root" --seed 5 --scenes 3 --seconds 0.5 --lidar-hz 4 --size 160x90 >/dev/null
"$studio" generate "$work/root" --out "$work/single" >/dev/null 2>&1

# The array job: one task per shard, one CPU each, logs per task.
cat > "$work/generate.sbatch" <<JOB
#!/usr/bin/env bash
#SBATCH --job-name=occ3d-generate
#SBATCH --array=0-2
#SBATCH --cpus-per-task=1
#SBATCH --output=$work/task-%a.log
exec "$studio" generate "$work/root" --out "$work/sharded" --threads 1 --json
JOB
start=$(date +%s)
sbatch --wait --parsable "$work/generate.sbatch" >"$work/job-id" || { echo "array job failed:"; tail -n 5 "$work"/task-*.log; exit 1; }
echo "array job $(cat "$work/job-id") finished in $(( $(date +%s) - start )) s"
for t in 0 1 2; do
    echo "task $t: $(grep '"event":"shard"' "$work/task-$t.log")"
done
"$studio" merge "$work/sharded"
if diff -r "$work/single" "$work/sharded"; then
    echo "identical: 3 Slurm array tasks + merge == a single run ($(find "$work/single" -type f | wc -l) files)"
    stop
    rm -rf "$work" 2>/dev/null || echo "note: could not remove $work"
else
    echo "the sharded run differs from the single run (kept in $work)"
    exit 1
fi
