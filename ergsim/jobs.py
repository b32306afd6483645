"""Running many independent jobs (scenarios, campaign cases) on this machine's processes.

One runner for every parallel command, so they behave alike:

- a job that raises becomes a failed result (``on_error``), and the others go on;
- a worker process that dies (killed, out of memory) is replaced and its unfinished jobs are
  run again, at most ``retries`` times; beyond that they become failed results;
- Ctrl-C: running jobs end at their next control tick with status ``interrupted`` (the
  run's own handler) and are dropped, queued jobs are not started, and :class:`Interrupted`
  is raised with every result finished before, so the caller can keep them and exit with
  code 130.

With one worker the jobs run in this process, with the same rules.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from ergsim.errors import ErgsimError, Terminated, interrupt_inside

#: Times the unfinished jobs of a dead worker are run again.
RETRIES = 1


class Interrupted(ErgsimError):
    """Ctrl-C stopped the jobs; ``results`` holds those that finished, by job."""

    def __init__(self, results: dict[Hashable, Any]) -> None:
        super().__init__(f"interrupted after {len(results)} job(s)")
        self.results = results


#: In a pool worker: Ctrl-C was pressed, so the jobs still queued for it are skipped.
_interrupted = False


def _mark_interrupted(signum: int, frame: object) -> None:
    global _interrupted
    _interrupted = True


def _worker_init() -> None:
    """Pool workers get Ctrl-C with the whole process group: between jobs it only marks the
    worker interrupted (during a run, the run's own handler ends the run at a tick's end)."""
    signal.signal(signal.SIGINT, _mark_interrupted)
    signal.signal(signal.SIGTERM, _mark_interrupted)


class _Skipped(Exception):
    """A queued job that a worker skipped because Ctrl-C was pressed."""


def _call(function: Callable[[Any], Any], job: Any) -> Any:
    if _interrupted:
        raise _Skipped
    return function(job)


def _context() -> multiprocessing.context.BaseContext:
    """Where pool workers come from: a fork server on Linux (a clean process that imported
    ergsim's simulation once, forked for each worker; safe in a process with threads, such as
    one that has run Ray, which a plain fork is not), spawned interpreters elsewhere."""
    if not sys.platform.startswith("linux"):
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["ergsim.simulation", "ergsim.sweep.runner"])
    return context


def run_jobs(
    function: Callable[[Any], Any],
    jobs: Sequence[Hashable],
    workers: int = 1,
    *,
    on_error: Callable[[Any, str], Any],
    on_result: Callable[[Any, Any], None] | None = None,
    interrupted: Callable[[Any], bool] = lambda result: False,
    retries: int = RETRIES,
) -> dict[Hashable, Any]:
    """``function(job)`` for every job, ``workers`` at a time; results by job.

    Args:
        function: picklable (a module-level function); returns the job's result.
        jobs: hashable job descriptions (arguments of ``function``), unique.
        workers: processes at once (1: in this process).
        on_error: ``on_error(job, message)`` makes the result of a job that raised or whose
            worker died.
        on_result: called in this process with (job, result) as each job finishes.
        interrupted: whether a result says its run was cut by Ctrl-C: it is dropped, and the
            remaining jobs stop as on Ctrl-C itself.
        retries: times the unfinished jobs of a dead worker are run again.

    Raises:
        Interrupted: Ctrl-C; it holds the results finished so far.
    """
    results: dict[Hashable, Any] = {}

    def finish(job: Hashable, result: Any) -> None:
        results[job] = result
        if on_result is not None:
            on_result(job, result)

    if workers <= 1:
        for job in jobs:
            try:
                result = function(job)
            except KeyboardInterrupt:
                raise Interrupted(results) from None
            except Exception as error:
                if interrupt_inside(error) is not None:  # a Ctrl-C a library wrapped
                    raise Interrupted(results) from None
                result = on_error(job, f"{type(error).__name__}: {error}")
            if interrupted(result):
                raise Interrupted(results)
            finish(job, result)
        return results

    context = _context()
    todo = list(jobs)
    attempts = 0
    while todo:
        pending: dict[Future, Hashable] = {}
        stopped = False
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_worker_init)
        try:
            pending = {pool.submit(_call, function, job): job for job in todo}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    job = pending.pop(future)
                    try:
                        result = future.result()
                    except BrokenProcessPool:
                        pending[future] = job  # its worker died: retried below
                        raise
                    except _Skipped:
                        stopped = True
                        continue
                    except Exception as error:
                        result = on_error(job, f"{type(error).__name__}: {error}")
                    if interrupted(result):
                        stopped = True
                        continue
                    finish(job, result)
                if stopped:
                    raise KeyboardInterrupt
        except BrokenProcessPool:
            pool.shutdown(wait=True, cancel_futures=True)
            todo = [job for job in todo if job not in results]
            attempts += 1
            if attempts > retries:
                for job in todo:
                    finish(job, on_error(job, "the worker process died (killed or crashed); not retried again"))
                return results
            continue
        except KeyboardInterrupt as interrupt:
            if isinstance(interrupt, Terminated):
                _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)
            for future, job in pending.items():  # runs that finished while Ctrl-C was handled
                finished = future.done() and not future.cancelled() and future.exception() is None
                if finished and not interrupted(future.result()):
                    finish(job, future.result())
            raise Interrupted(results) from None
        pool.shutdown(wait=True)
        todo = []
    return results


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Pass a SIGTERM on to the pool's workers: a running job ends at its next control tick
    (the run's own handler), a worker between jobs skips the rest."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(process.pid, signal.SIGTERM)
