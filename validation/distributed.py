"""`sph validate --scheduler ADDRESS`: the validation sweep on a Dask cluster (project issue 8).

Every `validation.jobs.Job` becomes one Dask task that runs `validation.jobs.execute` on a worker and
returns its results row (a small dict of metrics; the run's large outputs, VTK and series, stay in the
worker's runs/ folder, or under `out_root` when that names a folder every worker can reach).

Idempotent tasks. The task key is the run's input hash, computed on the client exactly as the local
cache computes it (`validation.jobs.job_key`; SPH: `validation.runner.run_key` of the checked scene;
interFoam: `validation.openfoam.api.cache_key`). A sweep that is stopped and restarted therefore maps onto the same
keys: a task still held on the scheduler is not submitted twice, and a finished run is read back from
the worker-side cache (summary.json) instead of being rerun. Jobs whose inputs hash to the same key are
one run and give one row.

Failures. A worker that dies mid-task has the task rescheduled on another worker by the scheduler
(up to `distributed.scheduler.allowed-failures`, default 3 deaths, then KilledWorker); an exception
raised by the task itself is retried `retries` times. Whatever happens, the client collects exactly one
row per distinct run: a task that still fails becomes a "failed" row, never a missing one.

Resources. Start workers with one task slot and the cores it may use declared as a resource:

    NUMBA_NUM_THREADS=4 dask worker tcp://HOST:8786 --nthreads 1 --resources "threads=4"

(`--nthreads 1`: one run per worker process, which then has the machine's cores for its Numba threads;
two runs in one process would share one OpenMP thread pool.) SPH tasks then ask for `{"threads": n}` and run with n Numba threads
(n: the `threads` argument, default the smallest "threads" any worker declares, so that every worker can
take every task); interFoam tasks ask for `{"mpi": np}` (np = 1, what `execute` runs) where workers
declare "mpi", else for `{"threads": np}`. When no worker declares resources, tasks are submitted
without them (said on stderr) and each run uses the worker's cores / its task slots as Numba threads.
Declare resources on all workers or on none: once some worker declares "threads", every SPH task asks
for it, and workers that declare none get no SPH tasks.

Stopping: Ctrl-C (or a lost client) releases the tasks; those not started are cancelled, those running
finish on their workers and land in the worker-side cache, so the restarted sweep gets them for free.
"""
from __future__ import annotations

import math
import os
import sys
import time

from .jobs import execute, job_key, was_cached
from .rows import failed_row

FOAM_NP = 1          # MPI ranks of an interFoam run as `execute` starts it
CONNECT_S = 60       # seconds the client tries to reach the scheduler before ClusterError


class ClusterError(RuntimeError):
    """The sweep cannot use the cluster at all (its scheduler unreachable, no worker joined, resources no worker
    has); raised before any task is submitted."""


def _run_task(job, out_root, threads):
    """What a worker runs: one job -> {"row": its results row, "cached": read from the worker's cache}.

    threads=None: decide here (see module doc)."""
    worker = ""
    try:
        from distributed import get_worker

        w = get_worker()
        worker = w.address
        if threads is None:
            declared = (getattr(w.state, "total_resources", None) or {}).get("threads")
            threads = int(declared) if declared else max(1, (os.cpu_count() or 1) // max(1, w.state.nthreads))
    except Exception:  # not on a worker (called directly)
        pass
    cached = was_cached(job, out_root)
    return {"row": execute(job, out_root, threads or 1), "cached": cached, "worker": worker}


def cluster_resources(client):
    """{resource name: [amount declared by each worker that declares it]} from the scheduler."""
    out = {}
    for w in client.scheduler_info(n_workers=-1)["workers"].values():
        for name, amount in (w.get("resources") or {}).items():
            out.setdefault(name, []).append(amount)
    return out


def plan_resources(jobs, resources, threads=None):
    """Per-job resource requests, given `cluster_resources`; ({} each when the cluster declares none).

    Returns (requests, threads): threads is what each SPH task runs with (None: the worker decides).
    Raises ValueError for a request that no worker could ever satisfy (the task would wait forever).
    """
    have_t, have_mpi = resources.get("threads"), resources.get("mpi")
    if threads is not None and threads < 1:
        raise ValueError(f"threads must be >= 1, got {threads}")
    if have_t:
        n = int(threads or min(have_t))
        if n > max(have_t):
            raise ValueError(f"threads={n} but no worker declares more than threads={max(have_t):g}")
    else:
        n = threads
    reqs = []
    for j in jobs:
        if j.solver == "interfoam":
            if have_mpi:
                if FOAM_NP > max(have_mpi):
                    raise ValueError(f"interFoam needs mpi={FOAM_NP}; workers declare at most {max(have_mpi):g}")
                reqs.append({"mpi": FOAM_NP})
            elif have_t:
                reqs.append({"threads": FOAM_NP})
            else:
                reqs.append({})
        else:
            reqs.append({"threads": n} if have_t else {})
    return reqs, n


def _dashboard(client):
    try:
        return client.dashboard_link
    except Exception:  # no dashboard service (bokeh not installed on the scheduler) or no answer
        return None


def run_on_cluster(jobs, address, out_root=None, progress=True, threads=None, retries=2,
                   heartbeat_s=30.0, wait_workers_s=120.0, client=None):
    """Run `jobs` on the Dask scheduler at `address`; returns one results row per distinct run key.

    Rows come back in job order; jobs that hash to the same key (the same run) give one row.
    `out_root`: a folder on the workers (shared or not) for the runs' outputs, as in `execute`; None: each
    worker's own runs/ folder ($SPH_RUNS_DIR there). `threads`: Numba threads per SPH task (see module doc).
    `retries`: Dask retries of a task that raised. `client`: an existing `distributed.Client` to reuse
    (else one is opened on `address` and closed at the end). Progress and the dashboard link go to stderr.
    """
    from distributed import Client, as_completed
    from distributed.client import FutureCancelledError

    def say(msg):
        if progress:
            print(msg, file=sys.stderr, flush=True)

    jobs = list(jobs)
    keys = [job_key(j) for j in jobs]
    own = client is None
    if own:
        try:
            client = Client(address, timeout=CONNECT_S)
        except (OSError, ValueError, TypeError) as e:  # unreachable (OSError after the timeout), a bad address
            raise ClusterError(f"cannot reach the Dask scheduler at {address!r}: {e} (is `dask scheduler` running "
                               "there? see validation/distributed.py)") from None
    try:
        link = _dashboard(client)
        say(f"sph validate: Dask scheduler {client.scheduler.address}" +
            (f", dashboard {link}" if link else " (no dashboard: install bokeh on the scheduler for one)"))
        if wait_workers_s:
            try:
                client.wait_for_workers(1, timeout=wait_workers_s)
            except TimeoutError:
                raise ClusterError(f"no worker joined the Dask scheduler at {address!r} within {wait_workers_s:g} s "
                                   "(start one: dask worker ADDRESS --nthreads 1)") from None
        res = cluster_resources(client)
        try:
            reqs, n = plan_resources(jobs, res, threads)
        except ValueError as e:
            raise ClusterError(str(e)) from None
        n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
        if not any(reqs):
            say(f"sph validate: the {n_workers} worker(s) declare no resources: tasks are submitted without "
                f"resource hints (start workers with --nthreads 1 --resources \"threads=N\" to pin a run's "
                f"cores; see validation/distributed.py)")
        else:
            say(f"sph validate: {n_workers} worker(s), resources {res}; SPH tasks ask for threads={n}")

        order, first = [], {}       # distinct keys in job order, and the first job of each
        for j, k, r in zip(jobs, keys, reqs):
            if k not in first:
                first[k] = (j, r)
                order.append(k)
        if len(order) < len(jobs):
            say(f"sph validate: {len(jobs) - len(order)} job(s) have the inputs of another job: run once")
        futs = {}
        for k in order:
            j, r = first[k]
            futs[k] = client.submit(_run_task, j, None if out_root is None else str(out_root), n, key=k,
                                    resources=r or None, retries=retries, pure=False)
        by_future = {f: k for k, f in futs.items()}
        rows, t0 = {}, time.perf_counter()
        est = {k: first[k][0].est_s for k in order}
        est_done, n_failed, n_cached = 0.0, 0, 0
        ac = as_completed(list(futs.values()))
        last = time.perf_counter()
        while not ac.is_empty():
            done = ac.next_batch(block=False) if ac.has_ready() else []
            if not done:
                if time.perf_counter() - last >= heartbeat_s:
                    say(_line(client, rows, order, None, None, False, n_failed, t0, est, est_done, futs))
                    last = time.perf_counter()
                time.sleep(0.1)
                continue
            for f in done:
                k = by_future[f]
                j = first[k][0]
                try:
                    out = f.result()
                    row, cached = out["row"], out["cached"]
                except (Exception, FutureCancelledError) as e:  # KilledWorker, an error after retries, ...
                    row, cached = failed_row(j, f"dask task {k}: {type(e).__name__}: {e}"), False
                if row["status"] != "ok":
                    n_failed += 1
                rk = str(row.get("run_key", ""))
                if not rk.startswith("failed-") and rk != k.rsplit("-", 1)[-1]:
                    say(f"sph validate: WARNING {j.label}: the worker's run key {rk} differs from the client's "
                        f"{k.rsplit('-', 1)[-1]} (different solver source or OpenFOAM on the worker?)")
                n_cached += cached
                if not cached:
                    est_done += est[k]
                rows[k] = row
                say(_line(client, rows, order, j, row, cached, n_failed, t0, est, est_done, futs))
                last = time.perf_counter()
        for f in futs.values():
            f.release()
        wall = time.perf_counter() - t0
        say(f"sph validate: cluster sweep done: {len(rows)} runs ({n_cached} from cache, {n_failed} failed) in "
            f"{wall:.1f} s")
        return [rows[k] for k in order]
    finally:
        if own:
            client.close()


def scheduler_executing(dask_scheduler):
    """Runs on the scheduler (`client.run_on_scheduler`): {worker address: keys it reports executing}."""
    return {ws.address: [str(ts.key) for ts in ws.executing] for ws in dask_scheduler.workers.values()}


def _running(client, futs):
    """How many of our tasks a worker is executing now (None when the scheduler does not answer)."""
    try:
        ours = set(futs)
        return sum(1 for ks in client.run_on_scheduler(scheduler_executing).values() for k in ks if k in ours)
    except Exception:
        return None


def _line(client, rows, order, job, row, cached, n_failed, t0, est, est_done, futs):
    wall = time.perf_counter() - t0
    total, done = len(order), len(rows)
    est_left = sum(est[k] for k in order if k not in rows)
    # ETA: the runs left, in the sweep's own measured pace (estimated seconds of work done per second)
    eta = wall * est_left / est_done if est_done > 0 else float("nan")
    running = _running(client, futs) if done < total else 0
    try:
        n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
    except Exception:
        n_workers = "?"
    head = (f"[{done}/{total}] {job.label}: {row['status']}" +
            (" (cached)" if cached else f" ({row.get('wall_time_s') or 0:.1f} s)")) if job else \
        f"[{done}/{total}] waiting"
    return (f"{head}  running {running if running is not None else '?'}, failed {n_failed}, workers {n_workers}, "
            f"elapsed {wall:.0f} s, ETA {'?' if not math.isfinite(eta) else f'{eta:.0f} s'}")
