#!/usr/bin/env python3
"""Run an organoid sweep on a SLURM cluster through dask-jobqueue.

Starts a dask scheduler in this process, asks SLURM (through dask-jobqueue's
SLURMCluster) for worker jobs - each job runs ``--cores`` single-threaded worker
processes, one simulation at a time each - prints the scheduler address, and runs

    organoid sweep SWEEP -o OUT --backend dask --scheduler ADDR

in a subprocess; its exit code is this script's (0 all finished, 1 some run failed,
2 bad input).  The cluster's jobs are cancelled when the sweep ends or this script is
interrupted.  Finished runs are files in OUT/runs/ (written atomically), so running
the script again resumes the sweep.

    python workflows/dask_cluster.py configs/paper/fig1f.yaml -o results/fig1f \\
        --workers 64 --cores 16 --memory 16GB --walltime 12:00:00 --queue compute

Run it where it may live as long as the sweep: a login node (if your site allows
long processes there, e.g. in tmux) or a small long SLURM job of its own (1 core,
1-2 GB) from which the worker jobs are submitted.  The workers must reach the
scheduler over the network (``--interface ib0`` if the default interface is not
routable between nodes) and must see the same Python environment (the workers are
started with this interpreter, sys.executable) and the same results directory.

``--print-job-script`` shows the worker job script and exits without submitting.
``--no-run`` starts the cluster, prints the address and the organoid command to run by
hand (from any machine that reaches the scheduler), and waits until Ctrl-C.

Needs dask-jobqueue (``pip install -e '.[cluster]'``); ``--help`` works without it.
"""
from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

#: Environment of the worker jobs: one simulation is one thread.
THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="dask_cluster.py",
        description="Run `organoid sweep --backend dask` on SLURM worker jobs started by dask-jobqueue.",
        epilog="Exit code: that of organoid sweep (0 all finished, 1 some run failed, 2 bad input); "
               "2 also when dask-jobqueue is missing.  See workflows/README.md.")
    p.add_argument("sweep", help="sweep spec (YAML), e.g. configs/paper/fig1f.yaml")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="results directory on a filesystem shared by all nodes (created; reused to resume)")
    p.add_argument("--workers", type=int, default=16,
                   help="dask workers in all = simulations at a time (rounded up to whole jobs; default 16)")
    p.add_argument("--cores", type=int, default=8,
                   help="cores per SLURM job = single-threaded worker processes per job (default 8)")
    p.add_argument("--memory", default=None,
                   help="memory per SLURM job, e.g. 8GB (default: 1GB per core; a N_c = 300 run needs ~250 MB)")
    p.add_argument("--walltime", default="04:00:00",
                   help="time limit per worker job (default 04:00:00); longer than the longest run")
    p.add_argument("--queue", "--partition", dest="queue", default=None, help="SLURM partition (#SBATCH -p)")
    p.add_argument("--account", default=None, help="SLURM account (#SBATCH -A)")
    p.add_argument("--interface", default=None,
                   help="network interface of workers and scheduler, e.g. ib0 (default: dask's choice)")
    p.add_argument("--local-directory", default=None,
                   help="node-local scratch for the dask workers (default: dask's, usually the working directory)")
    p.add_argument("--log-directory", default="dask-logs", help="SLURM logs of the worker jobs (default dask-logs)")
    p.add_argument("--job-extra", action="append", default=[], metavar="DIRECTIVE",
                   help="extra #SBATCH directive for worker jobs, e.g. --job-extra=--constraint=avx2 (repeatable)")
    p.add_argument("--prologue", action="append", default=[], metavar="COMMAND",
                   help="shell line run in each worker job before the worker starts, e.g. 'module load gcc' "
                        "(repeatable)")
    p.add_argument("--adapt", action="store_true",
                   help="adaptive scaling between 0 and --workers instead of a fixed number: jobs that end "
                        "(walltime) are replaced while work remains, idle ones are released")
    p.add_argument("--dashboard", default=":8787", help="dashboard address of the scheduler (default :8787)")
    p.add_argument("--sweep-args", default="", metavar="ARGS",
                   help="more options for organoid sweep, e.g. '--retry-failed' or '--quiet'")
    p.add_argument("--print-job-script", action="store_true", help="print the worker job script and exit")
    p.add_argument("--no-run", action="store_true",
                   help="start the cluster, print the scheduler address and the command, wait for Ctrl-C")
    args = p.parse_args(argv)
    if args.workers < 1 or args.cores < 1:
        p.error("--workers and --cores must be >= 1")
    if args.memory is None:
        args.memory = f"{args.cores}GB"
    return args


def organoid_command() -> list[str]:
    """The organoid CLI of this interpreter's environment."""
    exe = Path(sys.executable).with_name("organoid")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "organoid_cli.cli"]


def sweep_command(args: argparse.Namespace, address: str) -> list[str]:
    return [*organoid_command(), "sweep", args.sweep, "-o", args.output, "--backend", "dask",
            "--scheduler", address, "--jobs", str(args.workers), *shlex.split(args.sweep_args)]


def worker_prologue(args: argparse.Namespace) -> list[str]:
    lines = [f"export {' '.join(f'{v}=1' for v in THREAD_ENV)}"]
    if os.environ.get("ORGANOID_CACHE"):  # share the Thomson-shell cache of this environment
        lines.append(f"export ORGANOID_CACHE={shlex.quote(os.environ['ORGANOID_CACHE'])}")
    return lines + list(args.prologue)


def make_cluster(args: argparse.Namespace):
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError:
        print("dask_cluster.py: needs dask-jobqueue: pip install -e '.[cluster]' (or pip install dask-jobqueue); "
              "alternatively start a dask scheduler and workers yourself and run "
              "organoid sweep ... --backend dask --scheduler tcp://HOST:8786 (workflows/README.md)",
              file=sys.stderr)
        return None
    return SLURMCluster(
        job_name="organoid-dask",
        queue=args.queue,
        account=args.account,
        cores=args.cores,
        processes=args.cores,  # one thread per worker process
        memory=args.memory,
        walltime=args.walltime,
        interface=args.interface,
        local_directory=args.local_directory,
        log_directory=args.log_directory,
        job_extra_directives=list(args.job_extra),
        job_script_prologue=worker_prologue(args),
        scheduler_options={"dashboard_address": args.dashboard},
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not Path(args.sweep).is_file():
        print(f"dask_cluster.py: {args.sweep}: no such sweep file", file=sys.stderr)
        return 2
    cluster = make_cluster(args)
    if cluster is None:
        return 2
    try:
        if args.print_job_script:
            print(cluster.job_script())
            return 0
        if args.adapt:
            cluster.adapt(minimum=0, maximum=args.workers)
        else:
            cluster.scale(n=args.workers)
        address = cluster.scheduler_address
        cmd = sweep_command(args, address)
        jobs = -(-args.workers // args.cores)
        print(f"dask scheduler: {address}  (dashboard {cluster.dashboard_link})", flush=True)
        print(f"worker jobs: {jobs} x {args.cores} workers ({args.memory}, {args.walltime}) "
              f"{'adaptive' if args.adapt else 'requested'}; check with squeue -u $USER", flush=True)
        if args.no_run:
            print("run the sweep with:\n  " + shlex.join(cmd) + "\nCtrl-C here stops the cluster.", flush=True)
            while True:
                time.sleep(3600)
        print("+ " + shlex.join(cmd), flush=True)
        proc = subprocess.Popen(cmd)
        try:
            return proc.wait()
        except KeyboardInterrupt:  # the sweep got the same SIGINT: let it record and exit
            return proc.wait()
    except KeyboardInterrupt:
        return 130
    finally:
        cluster.close()  # cancels the worker jobs


if __name__ == "__main__":
    sys.exit(main())
