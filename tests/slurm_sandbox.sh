#!/usr/bin/env bash
# slurm_sandbox.sh COMMAND [ARGS...]: run COMMAND against a throwaway one-node SLURM.
#
# What `make cluster-test` uses to try workflows/ against the real engines. It
#   1. installs Debian's slurm-wlm and munge when they are missing (root and apt-get
#      needed; the packages' services are kept from starting while they install);
#   2. enters a private network namespace (unshare --net) whose only interface is the
#      loopback: every port opened from here on (slurmctld, slurmd, dask) exists on
#      127.0.0.1 of that namespace only, unreachable from outside, free of clashes;
#   3. writes a munge key and a slurm.conf for this machine (`slurmd -C`: its CPUs and
#      memory as one node, NodeAddr 127.0.0.1) into a temporary directory, starts
#      munged, slurmctld and slurmd there as child processes, waits until the node is idle;
#   4. runs COMMAND with SLURM_CONF pointing at that slurm.conf (SLURM_SANDBOX_DIR at the
#      directory, TMPDIR inside it), bounded by SLURM_SANDBOX_TIMEOUT seconds (default 900);
#   5. whatever happens (trap on exit, INT, TERM): cancels the jobs left, stops the
#      daemons, kills every process still in the namespace, deletes the directory, and
#      checks that nothing it started is left.
# Nothing outside the temporary directory is configured: no file in /etc, no service.
# Exit code: COMMAND's; 2 when the sandbox cannot be set up (one line on stderr saying why).
#
# Plugins chosen so that no cgroup, accounting database or PMIx is needed:
# proctrack/linuxproc, task/none, select/cons_tres with CR_Core, no accounting storage
# (sacct is unavailable: jobs are followed with squeue/scontrol; completed jobs stay
# visible to scontrol for MinJobAge = 300 s), completions logged by jobcomp/filetxt.
set -euo pipefail

PROG="slurm_sandbox.sh"
TIMEOUT="${SLURM_SANDBOX_TIMEOUT:-900}"
PACKAGES=(slurm-wlm munge)

die() { echo "${PROG}: $*" >&2; exit 2; }
say() { echo "${PROG}: $*" >&2; }

# ------------------------------------------------------------------ outside the namespace

missing_packages() {
    local p
    for p in "${PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
    done
}

install_packages() {
    # Install what is missing; the services of the packages must not start (a
    # policy-rc.d that denies them is put in place for the install when there is none).
    local need start policy="/usr/sbin/policy-rc.d" own_policy=""
    mapfile -t need < <(missing_packages)
    (( ${#need[@]} )) || return 0
    [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null || die "needs ${need[*]}: install them (apt-get install ${need[*]}) or run as root"
    start=$(date +%s)
    if [[ ! -e "$policy" ]]; then
        printf '#!/bin/sh\nexit 101\n' > "$policy" && chmod 755 "$policy" && own_policy=1
    fi
    say "installing ${need[*]} (apt-get)"
    local ok=1
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null 2>&1 \
        || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
                 "${need[@]}" >/dev/null; } || ok=""
    [[ -n "$own_policy" ]] && rm -f "$policy"
    [[ -n "$ok" ]] || die "apt-get install ${need[*]} failed"
    say "installed ${need[*]} in $(( $(date +%s) - start )) s"
}

netns_members() {
    # Processes whose network namespace is the one named by its /proc link text $1.
    local p
    for p in /proc/[0-9]*; do
        p=${p#/proc/}
        [[ "$p" == "$$" || "$p" == "$BASHPID" ]] && continue
        [[ "$(readlink "/proc/$p/ns/net" 2>/dev/null)" == "$1" ]] && echo "$p"
    done
    return 0
}

outer() {
    [[ $# -ge 1 ]] || die "usage: ${PROG} COMMAND [ARGS...]"
    [[ $(id -u) -eq 0 ]] || die "needs root (runs slurmctld and slurmd as root, in a network namespace of its own)"
    for tool in unshare ip readlink timeout; do
        command -v "$tool" >/dev/null || die "needs ${tool} (util-linux, iproute2, coreutils)"
    done
    unshare --net true 2>/dev/null || die "cannot create a network namespace (unshare --net): needs CAP_SYS_ADMIN"
    install_packages
    local rc=0 t0
    t0=$(date +%s)
    SANDBOX_DIR=$(mktemp -d /tmp/slurm-sandbox.XXXXXX)
    # The inner shell runs in the background so that a signal to this one is handled at
    # once; whatever ends this script, nothing of the namespace survives it.
    trap outer_cleanup EXIT
    trap 'exit 130' INT
    trap 'exit 143' TERM
    SLURM_SANDBOX_DIR="$SANDBOX_DIR" unshare --net -- bash "${BASH_SOURCE[0]}" --inner "$@" &
    INNER_PID=$!
    wait "$INNER_PID" || rc=$?
    INNER_PID=""
    say "sandbox ran for $(( $(date +%s) - t0 )) s; exit ${rc}"
    return "$rc"
}

outer_cleanup() {
    local rc=$? dir="${SANDBOX_DIR:-}" ns left
    set +e
    trap - EXIT INT TERM
    [[ -n "$dir" ]] || exit "$rc"
    if [[ -n "${INNER_PID:-}" ]]; then  # interrupted: let the inner shell clean up (bounded)
        kill -TERM "$INNER_PID" 2>/dev/null
        for _ in $(seq 300); do
            kill -0 "$INNER_PID" 2>/dev/null || break
            sleep 0.2
        done
    fi
    if [[ -s "$dir/netns" ]]; then
        ns=$(cat "$dir/netns")
        for _ in $(seq 50); do
            left=$(netns_members "$ns")
            [[ -z "$left" ]] && break
            sleep 0.2
        done
        if [[ -n "$left" ]]; then
            say "killing processes left in the sandbox: $(echo $left)"
            kill -KILL $left 2>/dev/null
            (( rc == 0 )) && rc=1
        fi
    fi
    rm -rf "$dir"
    exit "$rc"
}

# ------------------------------------------------------------------ inside the namespace

write_conf() {
    # slurm.conf of a one-node cluster: this machine (slurmd -C) at 127.0.0.1.
    local dir="$1" host node
    host=$(hostname -s)
    node=$(slurmd -C | head -n 1)
    [[ "$node" == NodeName=* ]] || die "slurmd -C printed no node line: ${node}"
    cat > "$dir/slurm.conf" <<EOF
# One-node SLURM of tests/slurm_sandbox.sh (temporary; deleted when it ends).
ClusterName=organoid-sandbox
SlurmctldHost=${host}(127.0.0.1)
SlurmctldPort=6817
SlurmdPort=6818
CommunicationParameters=NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${dir}/run/munge.socket
StateSaveLocation=${dir}/state
SlurmdSpoolDir=${dir}/spool
SlurmctldPidFile=${dir}/run/slurmctld.pid
SlurmdPidFile=${dir}/run/slurmd.pid
SlurmctldLogFile=${dir}/log/slurmctld.log
SlurmdLogFile=${dir}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=${dir}/log/jobcomp.txt
MpiDefault=none
ReturnToService=2
# SIGKILL 30 s after the SIGTERM of scancel or a time limit: SLURM's default (with 5 s a loaded
# 2-core machine killed a cancelled task before its script had logged the stop)
KillWait=30
${node} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=sandbox Nodes=${host} Default=YES MaxTime=INFINITE State=UP
EOF
}

wait_for() {
    # wait_for SECONDS WHAT COMMAND...: poll COMMAND until it succeeds; exit 2 naming WHAT.
    local limit="$1" what="$2" deadline
    shift 2
    deadline=$(( $(date +%s) + limit ))
    until "$@" >/dev/null 2>&1; do
        (( $(date +%s) < deadline )) || die "${what} not ready within ${limit} s (logs below)"
        sleep 0.3
    done
}

show_logs() {
    local f
    for f in "$SLURM_SANDBOX_DIR"/log/*; do
        [[ -s "$f" ]] && { echo "--- ${f##*/} (last lines)" >&2; tail -n 15 "$f" >&2; }
    done
    return 0
}

munge_works() { munge -n -S "$1" | unmunge -S "$1"; }
node_idle() { [[ "$(sinfo -h -N -o %T 2>/dev/null)" == idle ]]; }

declare -A DAEMON=()

start_daemons() {
    local dir="$1"
    mkdir -p "$dir/munge" "$dir/run" "$dir/log" "$dir/state" "$dir/spool"
    chmod 711 "$dir"          # munged wants its socket's directories traversable by all
    chmod 700 "$dir/munge"
    chmod 755 "$dir/run"
    head -c 1024 /dev/urandom > "$dir/munge/munge.key"
    chmod 400 "$dir/munge/munge.key"
    munged -F --key-file="$dir/munge/munge.key" --socket="$dir/run/munge.socket" \
        --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed" >"$dir/log/munged.out" 2>&1 &
    DAEMON[munged]=$!
    wait_for 20 munged munge_works "$dir/run/munge.socket"
    write_conf "$dir"
    export SLURM_CONF="$dir/slurm.conf"
    slurmctld -D -i >"$dir/log/slurmctld.out" 2>&1 &
    DAEMON[slurmctld]=$!
    wait_for 30 slurmctld scontrol ping
    slurmd -D -N "$(hostname -s)" >"$dir/log/slurmd.out" 2>&1 &
    DAEMON[slurmd]=$!
    wait_for 30 "the node (slurmd)" node_idle
    say "SLURM $(sinfo -V | awk '{print $2}') up: $(sinfo -h -N -o '%N %c CPUs %m MB %T'); SLURM_CONF=${SLURM_CONF}"
}

stop_pid() {
    # SIGTERM, up to 10 s of grace, then SIGKILL.
    local pid="$1"
    kill -TERM "$pid" 2>/dev/null || return 0
    for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null; return 0; }
        sleep 0.2
    done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    return 0
}

inner_cleanup() {
    local rc=$? ns left jobs
    set +e
    trap - EXIT INT TERM
    [[ -n "${CMD_PID:-}" ]] && stop_pid "$CMD_PID"
    if [[ -n "${DAEMON[slurmctld]:-}" ]] && kill -0 "${DAEMON[slurmctld]}" 2>/dev/null; then
        jobs=$(timeout 10 squeue -h -o %A 2>/dev/null | sort -u)
        if [[ -n "$jobs" ]]; then
            say "cancelling jobs left in the queue: $(echo $jobs)"
            timeout 10 scancel $jobs
            for _ in $(seq 75); do
                [[ -z "$(timeout 5 squeue -h -o %A 2>/dev/null)" ]] && break
                sleep 0.2
            done
        fi
    fi
    (( rc != 0 )) && show_logs
    for d in slurmd slurmctld munged; do
        [[ -n "${DAEMON[$d]:-}" ]] && stop_pid "${DAEMON[$d]}"
    done
    ns=$(readlink /proc/$$/ns/net)
    left=$(netns_members "$ns")
    if [[ -n "$left" ]]; then
        say "killing processes left in the sandbox: $(ps -o pid=,comm= -p $(echo $left | tr ' ' ,) | tr -s ' \n' ' ')"
        kill -KILL $left 2>/dev/null
    fi
    exit "$rc"
}

inner() {
    local dir="$SLURM_SANDBOX_DIR"
    readlink /proc/$$/ns/net > "$dir/netns"
    trap inner_cleanup EXIT
    trap 'exit 130' INT
    trap 'exit 143' TERM
    # The namespace's loopback, and a second loopback address: glibc's getaddrinfo with
    # AI_ADDRCONFIG (slurmctld's listening socket) finds no IPv4 when 127.0.0.1 is the
    # only address, and only 127.0.0.1 itself is discounted.
    { ip link set lo up && ip addr add 127.0.0.2/32 dev lo; } \
        || die "cannot set up the loopback interface of the network namespace"
    start_daemons "$dir"
    # Temporary files of COMMAND and its jobs (pytest's tmp_path, dask's scratch space)
    # go into the sandbox too, and with it.
    mkdir -p "$dir/tmp" && export TMPDIR="$dir/tmp"
    timeout --kill-after=15 "$TIMEOUT" "$@" &
    CMD_PID=$!
    local rc=0
    wait "$CMD_PID" || rc=$?
    CMD_PID=""
    (( rc == 124 )) && say "${1##*/} did not end within ${TIMEOUT} s (SLURM_SANDBOX_TIMEOUT): stopped"
    return "$rc"
}

if [[ "${1:-}" == "--inner" ]]; then
    shift
    inner "$@"
else
    outer "$@"
fi
