"""Running batches of runs: on Dask (``dask.distributed``) or in this process.

:class:`DaskExecutor` starts a ``LocalCluster`` in-process by default (one single-threaded
worker process per core: an fmpy run holds its core) or connects to an existing scheduler
(``--scheduler tcp://host:8786``, unchanged). Each task is one batch of runs
(:func:`.evaluate.run_batch`: a design's runs for one load); a task whose worker dies is
retried on another (``retries``) and, since every finished run is in the on-disk cache
before the task returns, the retry recomputes only the runs the dead worker had not
finished. Results are collected by key, so each appears exactly once however often a task
ran. A ``tqdm`` progress bar counts finished batches on stderr.

:class:`SerialExecutor` runs the same batches one after another in this process (``--workers
0``; tests, debugging).
"""

from __future__ import annotations

import os
import sys

from .evaluate import run_batch


class SerialExecutor:
    name = "serial (in process)"

    def __init__(self, progress: bool = False, stream=None):
        self.progress, self.stream = progress, stream or sys.stderr

    def run(self, batches: list[list[dict]], cache_dir, label: str = "runs") -> dict:
        out: dict = {}
        bar = _bar(len(batches), label, self.progress, self.stream)
        for b in batches:
            out.update(run_batch(b, cache_dir))
            bar.update(1)
        bar.close()
        return out

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class DaskExecutor:
    """``scheduler``: address of an existing cluster, or None for a LocalCluster of
    ``n_workers`` processes (default: the machine's cores)."""

    def __init__(self, scheduler: str | None = None, n_workers: int | None = None,
                 retries: int = 3, progress: bool = True, stream=None):
        from dask.distributed import Client, LocalCluster   # only when a study runs on Dask

        self.retries, self.progress, self.stream = retries, progress, stream or sys.stderr
        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="20s")
            except OSError as e:
                raise ConnectionError(f"--scheduler {scheduler}: cannot connect ({e})") from None
            self.name = f"Dask scheduler {scheduler}"
        else:
            import dask

            n = n_workers or os.cpu_count() or 1
            # no statistical profiler in the workers (it feeds the dashboard, which is off):
            # sampling every 10 ms cost ≈ 0.4 s CPU per 10 native runs (bench_sizing.py)
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                            dashboard_address=None, silence_logs=40)
            self.client = Client(self.cluster)
            self.name = f"Dask LocalCluster, {n} worker process(es)"

    def run(self, batches: list[list[dict]], cache_dir, label: str = "runs") -> dict:
        from dask.distributed import as_completed

        if not batches:
            return {}
        # pure=False: a fresh task key per submission (a reused key could hand back an
        # earlier task's result while the scheduler still holds it)
        futs = [self.client.submit(run_batch, b, cache_dir, retries=self.retries, pure=False)
                for b in batches]
        out: dict = {}
        bar = _bar(len(futs), label, self.progress, self.stream)
        try:
            for fut in as_completed(futs):
                out.update(fut.result())
                bar.update(1)
        finally:
            bar.close()
        missing = [j["name"] for b in batches for j in b if j["key"] not in out]
        if missing:
            raise RuntimeError(f"{len(missing)} run(s) came back from no task: {', '.join(missing[:3])}")
        return out

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def _bar(total: int, label: str, show: bool, stream):
    if not show:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="batch", file=stream, dynamic_ncols=True)


def make_executor(scheduler: str | None = None, workers: int | None = None, progress: bool = True,
                  stream=None):
    """``workers == 0`` and no scheduler: in this process; otherwise Dask."""
    if scheduler is None and workers == 0:
        return SerialExecutor(progress=progress, stream=stream)
    return DaskExecutor(scheduler=scheduler, n_workers=workers, progress=progress, stream=stream)
