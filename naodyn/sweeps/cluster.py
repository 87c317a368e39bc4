"""Where a sweep's chunks run: in this process, on a Dask cluster of this machine's cores, or on an existing cluster.

:func:`connect` opens the scheduler, :func:`map_chunks` calls ``function(chunk, *args)`` for every chunk on it and
yields the results as they complete. The scheduler is

* ``"inline"``: one chunk after another in this process, in order — no Dask at all (tests, cheap searches);
* ``"local"`` (the default of ``naodyn sweep``): a :class:`distributed.LocalCluster` of worker processes on this
  machine, one thread each (``workers``, default: the number of cores, at most the number of chunks), started for
  the sweep and stopped after it, its logs kept quiet;
* an address such as ``tcp://HOST:8786``: a running ``dask scheduler`` with its ``dask worker`` processes
  (:data:`CONNECT_TIMEOUT` to answer, else :class:`~naodyn.errors.SchedulerUnreachable`). The workers must import
  the same naodyn: ``function`` is sent by reference, by its module and name.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from naodyn import validation
from naodyn.errors import OutOfRange, SchedulerUnreachable

#: Seconds a scheduler given by address has to answer.
CONNECT_TIMEOUT = 5.0
#: The schedulers that are not addresses.
LOCAL = ("inline", "local")

_C = TypeVar("_C")
_R = TypeVar("_R")


def workers_for(workers: int | None, chunks: int) -> int:
    """The number of local worker processes: ``workers`` (≥ 1) or the cores, at most one per chunk."""
    n = (os.cpu_count() or 1) if workers is None else validation.integer("workers", workers, low=1, high=1024)
    return max(1, min(n, chunks))


def check_workers(scheduler: str, workers: int | None) -> None:
    """Refuse ``workers`` for any scheduler but ``local`` (inline runs in this process; an address has its own)."""
    if workers is not None and scheduler == "inline":
        raise OutOfRange("workers", workers, "omitted for the inline scheduler (it runs in this process)")
    if workers is not None and scheduler not in LOCAL:
        raise OutOfRange("workers", workers, "omitted with a scheduler address (its workers run the sweep)")


@contextlib.contextmanager
def connect(scheduler: str, workers: int | None = None, chunks: int = 1) -> Iterator[Any]:
    """None for ``inline``; else a :class:`distributed.Client` of the ``local`` cluster (:func:`workers_for`
    processes) or of a scheduler address, closed (and the local cluster stopped) when the block ends; ``workers``
    checked by :func:`check_workers`."""
    check_workers(scheduler, workers)
    if scheduler == "inline":
        yield None
        return
    from distributed import Client, LocalCluster

    if scheduler == "local":
        n = workers_for(workers, chunks)
        with (
            LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                silence_logs=logging.ERROR,
                dashboard_address=":0",  # its HTTP server on a free port, not 8787 of a `dask scheduler`
            ) as cluster,
            Client(cluster) as c,
        ):
            yield c
        return
    try:
        c = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SchedulerUnreachable(
            f"cannot reach the Dask scheduler {scheduler!r} within {CONNECT_TIMEOUT:g} s ({type(exc).__name__}: "
            f"{' '.join(str(exc).split()) or 'no answer'}); valid: the address of a running `dask scheduler`, "
            "e.g. tcp://HOST:8786, or inline / local"
        ) from exc
    with c:
        yield c


def map_chunks(
    function: Callable[..., _R], args: tuple[Any, ...], chunks: Sequence[_C], client: Any = None
) -> Iterator[tuple[int, _R]]:
    """Yield (chunk number, ``function(chunk, *args)``) for every chunk as it completes: in order in this process
    when ``client`` is None, else as tasks of the Dask ``client`` (:func:`connect`; ``args`` sent once to every
    worker). The first exception of a chunk is raised here and the remaining chunks are cancelled."""
    if client is None:
        for i, chunk in enumerate(chunks):
            yield i, function(chunk, *args)
        return
    if not chunks:
        return
    from distributed import as_completed

    shared = client.scatter(list(args), broadcast=True) if args else []
    futures = {client.submit(function, chunk, *shared, pure=False): i for i, chunk in enumerate(chunks)}
    try:
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        client.cancel(list(futures))
