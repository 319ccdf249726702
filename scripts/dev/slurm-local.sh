#!/usr/bin/env bash
# A one-node Slurm on localhost, with job accounting (sacct), to run scripts/slurm-array.sh as a
# cluster would: munge, MariaDB, slurmdbd, slurmctld and slurmd from Debian's packages. Run as
# root on a Debian machine; installs the packages when missing, writes the configuration under
# /etc/slurm, starts the daemons, and waits until the node takes jobs. Idempotent.
#   scripts/dev/slurm-local.sh          # start
#   scripts/dev/slurm-local.sh stop     # stop every daemon it started
set -euo pipefail

if [ "${1:-}" = stop ]; then
  pkill -x slurmd || true; pkill -x slurmctld || true; pkill -x slurmdbd || true
  pkill -x mariadbd || true; pkill -x munged || true
  exit 0
fi

packages=(slurm-wlm slurmdbd mariadb-server munge)
if ! dpkg -s "${packages[@]}" > /dev/null 2>&1; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${packages[@]}" > /dev/null
fi

cpus=$(nproc)
memory=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
host=$(hostname -s)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge /var/run/slurm
chown slurm:slurm /var/spool/slurmctld /var/log/slurm /var/run/slurm

cat > /etc/slurm/slurm.conf <<EOF
ClusterName=mjgrasp-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=slurm
SlurmctldPidFile=/var/run/slurm/slurmctld.pid
SlurmdPidFile=/var/run/slurm/slurmd.pid
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=127.0.0.1
JobAcctGatherType=jobacct_gather/linux
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
cat > /etc/slurm/slurmdbd.conf <<EOF
AuthType=auth/munge
DbdHost=localhost
DbdAddr=127.0.0.1
SlurmUser=slurm
PidFile=/var/run/slurm/slurmdbd.pid
LogFile=/var/log/slurm/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StoragePass=mjgrasp-local
StorageLoc=slurm_acct_db
EOF
chown slurm:slurm /etc/slurm/slurmdbd.conf
chmod 600 /etc/slurm/slurmdbd.conf

wait_for() {  # description, command…
  local what=$1; shift
  for _ in $(seq 60); do "$@" > /dev/null 2>&1 && return 0; sleep 1; done
  echo "slurm-local: $what did not come up" >&2
  exit 1
}

[ -s /etc/munge/munge.key ] || { mungekey --create > /dev/null 2>&1 || /usr/sbin/create-munge-key -f > /dev/null; }
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
pgrep -x munged > /dev/null || runuser -u munge -- /usr/sbin/munged
wait_for munge munge -n

if ! pgrep -x mariadbd > /dev/null; then
  mkdir -p /run/mysqld && chown mysql:mysql /run/mysqld
  (mysqld_safe --user=mysql > /dev/null 2>&1 &)
fi
wait_for MariaDB mysqladmin ping
mysql -e "CREATE DATABASE IF NOT EXISTS slurm_acct_db; CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY 'mjgrasp-local'; GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost'; FLUSH PRIVILEGES;"

pgrep -x slurmdbd > /dev/null || slurmdbd
wait_for slurmdbd sacctmgr -n list cluster
sacctmgr -i add cluster mjgrasp-local > /dev/null 2>&1 || true
pgrep -x slurmctld > /dev/null || slurmctld
wait_for slurmctld scontrol ping
pgrep -x slurmd > /dev/null || slurmd
wait_for "the node" bash -c "sinfo -h -o %T | grep -qE '^(idle|mixed|allocated)'"
sinfo
