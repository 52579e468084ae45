#!/usr/bin/env bash
# A real single-node SLURM cluster on this machine (munged, slurmctld, slurmd; no systemd, no
# cgroups), the tiny study submitted through Snakemake's cluster mode (`--cluster "sbatch ..."`),
# and its study.csv compared with the local `koi study` run's. The daemons are stopped at the end.
# Needs root and the Debian packages slurm-wlm, munge, snakemake (exit 77, skipped, without them).
# Usage: slurm_single_node.sh KOI SOURCE_DIR WORK_DIR
set -euo pipefail
koi=$1 src=$2 work=$3
for tool in munged slurmctld slurmd sbatch sinfo snakemake; do
  if ! command -v "$tool" >/dev/null && [ ! -x "/usr/sbin/$tool" ]; then
    echo "SKIP: $tool is missing (Debian packages slurm-wlm, munge, snakemake: apt-get install -y slurm-wlm munge snakemake)"
    exit 77
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: a single-node SLURM needs root (munged runs as munge, the slurm daemons as root)"
  exit 77
fi
export PATH=$PATH:/usr/sbin OMP_WAIT_POLICY=passive
rm -rf "$work"
mkdir -p "$work/slurm/state" "$work/slurm/spool"
S=$work/slurm
export SLURM_CONF=$S/slurm.conf
export USER=${USER:-root}

started_munged=0
stop_all() {
  for f in "$S/slurmd.pid" "$S/slurmctld.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
  if [ "$started_munged" = 1 ] && [ -s /run/munge/munged.pid ]; then
    kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
  fi
}
trap stop_all EXIT

# munge: its default key file (made by the package, or here) and its run folder owned by munge.
if [ ! -s /etc/munge/munge.key ]; then
  mungekey --create --keyfile=/etc/munge/munge.key
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
if ! munge -n >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged
  started_munged=1
  for _ in $(seq 50); do munge -n >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n | unmunge >/dev/null

host=$(hostname)
cpus=$(nproc)
mem_mb=$(awk '/MemAvailable/ { print int($2 / 1024 * 0.8) }' /proc/meminfo)
cat >"$SLURM_CONF" <<EOF
ClusterName=koi-test
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=koi Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
  sinfo -h -o '%t' 2>/dev/null | grep -qE '^idle' && break
  sleep 0.5
done
if ! sinfo -h -o '%t' | grep -qE '^idle'; then
  echo "FAIL: the SLURM node did not come up: $(sinfo 2>&1 | tail -n 2)"
  tail -n 20 "$S/slurmctld.log" "$S/slurmd.log"
  exit 1
fi
srun -p koi hostname >/dev/null

spec=$src/tests/study/tiny.json
"$koi" study "$spec" -o "$work/local" --jobs 2 --threads 2 >"$work/local.out"
"$koi" study "$spec" -o "$work/cluster" --jobs 2 --threads 2 --snakefile >/dev/null
# through_sbatch DIR WHAT RESULT: runs DIR/Snakefile through sbatch, requires two SLURM job logs
# and RESULT byte-identical to the local run's (LOCAL_DIR/RESULT).
through_sbatch() {
  local dir=$1 what=$2 result=$3 local_dir=$4 n
  if ! (cd "$dir" && snakemake --jobs 2 --latency-wait 30 \
          --cluster "sbatch -p koi -c {threads} -o $dir/slurm-%j.out" >"$dir.snakemake.out" 2>&1); then
    tail -n 40 "$dir.snakemake.out"
    exit 1
  fi
  n=$(ls "$dir"/slurm-*.out 2>/dev/null | wc -l)
  if [ "$n" -lt 2 ]; then
    echo "FAIL: expected the two $what to run as SLURM jobs, found $n job logs"
    exit 1
  fi
  if ! cmp "$local_dir/$result" "$dir/$result"; then
    diff "$local_dir/$result" "$dir/$result" || true
    exit 1
  fi
  echo "OK: $n SLURM jobs; $result of the $what through sbatch equals the local run's"
}
through_sbatch "$work/cluster" points study.csv "$work/local"


# The same for a batch of koi run over a folder of videos (two rendered clips): its Snakefile
# (koi run FOLDER -o DIR --snakefile) through sbatch gives the local batch's index.csv.
mkdir -p "$work/videos"
for c in ht mt; do
  "$koi" render "$src/data/cases/$c.json" -o "$work/videos/$c.avi" --speed 0.5 --width 320 --height 160 \
    --pixels-per-metre 2500 --noise 0.01 >/dev/null
done
flags=(--fps 100 --pixels-per-metre 2500 --cells-per-length 16 --jobs 2)
"$koi" run "$work/videos" -o "$work/videos_local" "${flags[@]}" >"$work/videos_local.out"
"$koi" run "$work/videos" -o "$work/videos_cluster" "${flags[@]}" --snakefile >/dev/null
through_sbatch "$work/videos_cluster" videos index.csv "$work/videos_local"
