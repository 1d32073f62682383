"""Where jobs run: in this process (serial), a local process pool, or Ray.

Every backend yields each :class:`~socialpoint.population.jobs.JobResult` as soon as
its job finishes, for the runner to store; each job is deterministic in its spec, so the
results do not depend on the backend. Jobs that depend on others (a generation taught by
the robot of an earlier job) are released by ``more``: after the runner has taken a
result (stored it, written its files), the backend asks ``more(result)`` for the jobs that
result has made ready and starts them at once, while the others run on — the backend runs
the dependency graph: nothing waits for a whole generation.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import socket
import sys
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from socialpoint.population.jobs import JobError, JobResult, JobSpec, run_job
from socialpoint.processes import spawning, start_worker, stop_workers

BACKENDS = ("serial", "process", "ray")
#: ``more(result)``: the jobs a finished job has made ready.
Release = Callable[[JobResult], Sequence[JobSpec]]


def _nothing(_res: JobResult) -> Sequence[JobSpec]:
    return ()


class BackendError(Exception):
    """A backend could not start (e.g. Ray missing or the cluster unreachable)."""


def default_workers() -> int:
    """Workers when none are asked for: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _quiet_job(spec: JobSpec) -> JobResult:
    return run_job(spec)


def run_serial(specs: Sequence[JobSpec], *, on_step: Callable[[int], None] | None = None,
               on_measure: Callable[[str, str, str, int, int], None] | None = None,
               more: Release = _nothing) -> Iterator[JobResult]:
    """Run the jobs one after the other in this process (released jobs after the rest).
    ``on_measure``: as each evaluation measure starts, with the job, the robot, the measure,
    how many are done and how many there are."""
    queue = deque(specs)
    while queue:
        spec = queue.popleft()
        measured = None if on_measure is None else (
            lambda *args, _job=spec.job_id: on_measure(_job, *args))
        res = run_job(spec, on_step=on_step, on_measure=measured)
        yield res
        queue.extend(more(res))


def run_process(specs: Sequence[JobSpec], *, workers: int, more: Release = _nothing,
                job: Callable[[JobSpec], JobResult] = _quiet_job) -> Iterator[JobResult]:
    """Run the jobs in a pool of ``workers`` fresh (spawned) processes.

    A job is handed to the pool only when a worker is free (the pool itself would take
    more, and start them whatever happens meanwhile). If a job fails, no job starts after
    it: the jobs the other workers are running are finished and yielded (the runner stores
    them, so a resumed run does not make them again), and then the first failure is
    raised. ``job``: what a worker runs for a spec (a module-level function; tests)."""
    ctx = multiprocessing.get_context("spawn")
    queue = deque(specs)
    failed: Exception | None = None
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=start_worker,
                               initargs=(os.getpid(),))      # (a killed run leaves none)
    try:
        running: set = set()
        while True:
            while failed is None and queue and len(running) < workers:
                with spawning():                   # (a worker may start here)
                    running.add(pool.submit(job, queue.popleft()))
            if not running:
                break
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                try:
                    res = fut.result()
                except Exception as exc:           # the first failure: nothing more starts
                    failed = failed or exc
                    continue
                yield res
                if failed is None:
                    queue.extend(more(res))
    except BaseException:
        # interrupted (Ctrl-C, SIGINT to this process alone, the caller gone): the jobs
        # running are stopped now, not waited for and then dropped
        stop_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    if failed is not None:
        raise failed


def run_ray(specs: Sequence[JobSpec], *, workers: int, address: str | None = None,
            more: Release = _nothing,
            job: Callable[[JobSpec], JobResult] = _quiet_job) -> Iterator[JobResult]:
    """Run the jobs as Ray tasks: a local Ray with ``workers`` CPUs, or the cluster at ``address``.

    As :func:`run_process`: a job is handed to Ray only when a CPU is free for it (the
    local Ray's ``workers``, or the cluster's CPUs when it starts), and if a job fails
    nothing starts after it; the jobs already running are finished and yielded, and then
    the first failure is raised (a job that cannot run as its own :class:`JobError`).
    ``job``: what a task runs for a spec (a module-level function; tests)."""
    ray = _import_ray()
    started = _start_ray(ray, workers=workers, address=address)
    slots = workers if not address else max(1, int(ray.cluster_resources().get("CPU", workers)))
    failed: BaseException | None = None
    try:
        task = ray.remote(num_cpus=1, max_retries=2)(job)
        queue = deque(specs)
        pending: list = []
        while True:
            while failed is None and queue and len(pending) < slots:
                pending.append(task.remote(queue.popleft()))
            if not pending:
                break
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    res = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:   # the first failure: nothing more starts
                    failed = failed or (exc.cause if isinstance(exc.cause, JobError) else exc)
                    continue
                yield res
                if failed is None:
                    queue.extend(more(res))
    finally:
        if started:
            ray.shutdown()
    if failed is not None:
        raise failed


def _import_ray():  # noqa: ANN202  (the ray module, imported only when asked for)
    try:
        import ray
    except ImportError:
        raise BackendError("the ray backend needs Ray: pip install 'socialpoint[ray]'") from None
    return ray


def _start_ray(ray, *, workers: int, address: str | None) -> bool:  # noqa: ANN001
    """Connect to Ray (a local Ray with ``workers`` CPUs, or the cluster at ``address``)
    unless this process already is; whether it connected now (and so should shut down)."""
    if ray.is_initialized():
        return False
    if address:
        check_reachable(address)
    kwargs = {"address": address} if address else {"num_cpus": workers}
    try:
        # a cluster that answers but is not Ray's: its native client warns on stderr once
        # a second until it gives up, and the error below says it in one line
        with _native_stderr_to_devnull() if address else contextlib.nullcontext():
            ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False,
                     **kwargs)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise BackendError(f"cannot start Ray{f' at {address!r}' if address else ''}: "
                           f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                           ) from None
    return True


@contextlib.contextmanager
def connected(backend: str, *, workers: int | None = None, address: str | None = None
              ) -> Iterator[None]:
    """What ``backend`` needs before its first job, started now and stopped at the end: Ray's
    connection (a local Ray, or the cluster at ``address``), which :func:`execute` then uses;
    nothing for the other backends. A run enters it before it writes anything, so a backend
    that cannot start leaves nothing behind.

    Raises:
        BackendError: As :func:`execute`: an unknown backend, an address without Ray,
            workers with an address, Ray missing, or a cluster that cannot be reached.
    """
    _check_backend(backend, address, workers)
    if backend != "ray":
        yield
        return
    ray = _import_ray()
    started = _start_ray(ray, workers=workers or default_workers(), address=address)
    try:
        yield
    finally:
        if started:
            ray.shutdown()


def _check_backend(backend: str, address: str | None, workers: int | None) -> None:
    if backend not in BACKENDS:
        raise BackendError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if address is not None and backend != "ray":
        raise BackendError("--address names a Ray cluster; it needs --backend ray")
    if address and workers is not None:        # (run_ray takes the cluster's CPUs)
        raise BackendError(f"--workers {workers}: a Ray cluster (--address) runs as many jobs at "
                           "once as it has CPUs; leave --workers out")


@contextlib.contextmanager
def _native_stderr_to_devnull() -> Iterator[None]:
    """File descriptor 2 sent to the null device meanwhile (what native code writes there
    too, which ``sys.stderr`` does not catch)."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


#: Seconds to wait for a Ray cluster's head to answer before giving up.
CONNECT_TIMEOUT = 10.0


#: What an HTTP/2 client says first (RFC 9113 §3.4): the preface and an empty SETTINGS
#: frame. Ray's cluster head (its GCS, and the Ray Client server behind ``ray://``) speaks
#: gRPC, so it answers with a SETTINGS frame of its own.
_HTTP2_HELLO = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
#: The frame type of SETTINGS, the fourth byte of a frame's 9-byte header.
_SETTINGS = 4


def check_reachable(address: str, *, timeout: float = CONNECT_TIMEOUT) -> None:
    """Fail fast, with one line, unless a gRPC server answers at a Ray cluster address
    ``HOST:PORT`` (or ``ray://HOST:PORT``): Ray itself would keep retrying for minutes, and
    against a server that is not Ray's (one that accepts and says nothing, or speaks
    another protocol) it waits longer still.

    Raises:
        BackendError: A malformed address, no answer within ``timeout`` seconds, or an
            answer that is not gRPC's.
    """
    if address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise BackendError(f"a Ray cluster address is HOST:PORT (or ray://HOST:PORT), got {address!r}")
    deadline = time.monotonic() + timeout
    try:
        conn = socket.create_connection((host.strip("[]"), int(port)), timeout=timeout)
    except OSError as exc:
        raise BackendError(f"cannot reach a Ray cluster at {address!r} within {timeout:g} s: "
                           f"{exc.strerror or exc}") from None
    header = b""
    with conn:
        try:
            conn.settimeout(max(0.1, deadline - time.monotonic()))
            conn.sendall(_HTTP2_HELLO)
            while len(header) < 9:
                got = conn.recv(9 - len(header))
                if not got:
                    break
                header += got
        except TimeoutError:
            raise BackendError(f"{address!r} accepts connections but does not answer as a Ray "
                               f"cluster within {timeout:g} s") from None
        except OSError:
            pass                                  # (reset, or closed: not an answer)
    if len(header) < 9 or header[3] != _SETTINGS:
        raise BackendError(f"{address!r} answers, but not as a Ray cluster (no gRPC server "
                           "there)")


def execute(specs: Sequence[JobSpec], *, backend: str = "serial", workers: int | None = None,
            address: str | None = None, on_step: Callable[[int], None] | None = None,
            on_measure: Callable[[str, str, str, int, int], None] | None = None,
            more: Release = _nothing) -> Iterator[JobResult]:
    """Run ``specs`` on ``backend``; yields results as they finish (in any order).

    Args:
        specs: The jobs ready to run.
        more: Called with each result once the caller has taken it: the jobs it made
            ready, started at once.
        backend: ``"serial"``, ``"process"`` or ``"ray"``.
        workers: Parallel workers (process, local Ray); default: the usable CPUs.
        address: A Ray cluster's address (``--address``); None starts a local Ray.
        on_step: Per-step callback (serial backend only, for the progress bar).
        on_measure: Per-measure callback of the evaluations (serial backend only; see
            :func:`run_serial`).
    """
    _check_backend(backend, address, workers)
    if not specs:
        return iter(())
    n = workers or default_workers()
    if backend == "serial":
        return run_serial(specs, on_step=on_step, on_measure=on_measure, more=more)
    if backend == "process":
        return run_process(specs, workers=n, more=more)
    return run_ray(specs, workers=n, address=address, more=more)
