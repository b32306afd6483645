"""Where a sweep's cases run: this machine's processes, or a Ray cluster.

Both executors take the same cases and options and give the same :class:`CaseResult` per case
(:func:`ergsim.sweep.runner.run_case` runs it either way), streamed to ``on_result`` as cases
finish; both survive a worker killed mid-case (the case runs again, at most ``retries`` times,
then is a failed row) and turn Ctrl-C into :class:`ergsim.jobs.Interrupted` holding the results
finished so far.

Ray: without an address, a local instance is started on the loopback interface with ``workers``
CPUs and shut down at the end; ``address`` (``auto``, ``ray://host:port``) joins an existing
cluster. The trace files the cases read travel in the job's runtime environment (a working
directory with each file under :func:`~ergsim.sweep.runner.shipped_name`), so the nodes need no
copy of the sweep's files; they need Python with the same ergsim version installed (its compiled
kernel and PyBullet cannot be shipped as source), which every case checks.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from typing import Any

from ergsim.jobs import Interrupted, run_jobs
from ergsim.sweep.cases import Case
from ergsim.sweep.runner import CaseResult, RunOptions, failed_row, run_case, shipped_name

EXECUTORS = ("local", "ray")
#: Times a case whose worker died is run again.
RETRIES = 2

OnResult = Callable[[Case, CaseResult], None]


class _Job:
    """A case as a job of :func:`ergsim.jobs.run_jobs`: hashable by its index, picklable."""

    def __init__(self, case: Case, options: RunOptions) -> None:
        self.case, self.options = case, options

    def __hash__(self) -> int:
        return hash(self.case.index)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Job) and other.case.index == self.case.index


def _run_job(job: _Job) -> CaseResult:
    return run_case(job.case, job.options)


def run_local(
    cases: Sequence[Case], options: RunOptions, workers: int, on_result: OnResult, on_start: Callable[[int], None]
) -> None:
    """Run ``cases`` on ``workers`` processes of this machine (1: in this process)."""
    jobs = [_Job(case, options) for case in cases]
    on_start(min(workers, len(jobs)))
    run_jobs(
        _run_job,
        jobs,
        workers,
        on_error=lambda job, message: CaseResult(job.case.index, failed_row(job.case, message)),
        on_result=lambda job, result: on_result(job.case, result),
        interrupted=lambda result: result.row.get("status") == "interrupted",
        retries=RETRIES,
    )


def _ray_case(case: Case, options: RunOptions) -> CaseResult:
    """A Ray task: the case, its trace files read from the shipped working directory."""
    return run_case(case, options, shipped_root=os.getcwd() if case.files else None)


def _bundle(cases: Sequence[Case]) -> str:
    """A folder with every trace file the cases read, under its shipped name."""
    folder = tempfile.mkdtemp(prefix="ergsim-sweep-files-")
    for case in cases:
        for _, file in case.files:
            target = os.path.join(folder, shipped_name(file))
            if not os.path.exists(target):
                shutil.copyfile(file, target)
    return folder


def start_local_ray(workers: int, runtime_env: dict[str, Any] | None = None) -> None:
    """A Ray instance on this machine for ``workers`` CPUs, on the loopback interface only,
    without dashboard or worker output forwarding."""

    # optional dependency (ergsim[ray]): only the Ray executor imports it
    import ray

    ray.init(
        num_cpus=workers,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        logging_level=logging.WARNING,
        log_to_driver=False,
        runtime_env=runtime_env,
    )


def run_ray(
    cases: Sequence[Case],
    options: RunOptions,
    workers: int,
    on_result: OnResult,
    on_start: Callable[[int], None],
    address: str | None = None,
) -> None:
    """Run ``cases`` as Ray tasks (one CPU each), on a local instance of ``workers`` CPUs or
    on the cluster at ``address``."""

    # optional dependency (ergsim[ray]): only the Ray executor imports it
    import ray

    bundle = _bundle(cases)
    started_here = address is None and not ray.is_initialized()
    runtime_env: dict[str, Any] = {"working_dir": bundle}
    try:
        if started_here:
            start_local_ray(workers, runtime_env)
        elif not ray.is_initialized():
            ray.init(address=address, logging_level=logging.WARNING, log_to_driver=False, runtime_env=runtime_env)
        task = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=False)(_ray_case)
        pending = {task.options(name=case.name).remote(case, options): case for case in cases}
        cpus = int(ray.cluster_resources().get("CPU", workers))
        try:
            while pending:
                on_start(min(cpus, len(pending)))
                done, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
                for ref in done:
                    case = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except (ray.exceptions.RayError, OSError) as error:  # retries used up, or lost
                        result = CaseResult(case.index, failed_row(case, f"{type(error).__name__}: {error}"))
                    on_result(case, result)
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise Interrupted({}) from None
    finally:
        if started_here:
            ray.shutdown()
        shutil.rmtree(bundle, ignore_errors=True)
