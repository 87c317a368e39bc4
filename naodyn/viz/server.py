"""The meshcat server subprocess that every view runs, owned by a :class:`MeshcatSession`.

naodyn starts the server itself (``python -u naodyn/viz/_meshcat_server.py``: meshcat's own ``ZMQWebSocketBridge``,
made to listen on one address), keeps its process handle from the start and reads the URLs it prints, so the server
is terminated on every way out: normal return, exception, KeyboardInterrupt, SIGTERM (turned into ``SystemExit``
while a session is open in the main thread), interpreter exit, and, on Linux, the death of the Python process itself.

Every socket the server listens on is bound to 127.0.0.1 by default: meshcat's own ``meshcat-server`` would serve
the viewer on every interface. ``host=`` moves the web server (page and WebSocket) to another address; the ZMQ
command socket stays on 127.0.0.1 in any case.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import io
import ipaddress
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any, TypeVar

import meshcat
import zmq

from naodyn.errors import InvalidHost, MeshcatError

#: Seconds to wait for the meshcat server to start and to answer each request.
SERVER_TIMEOUT = 60.0
#: The server's launcher, run as a script (see its docstring).
_LAUNCHER = Path(__file__).with_name("_meshcat_server.py")
#: The address the viewer is served on unless told otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"

#: What a session or ``naodyn view --host`` says about another address.
HOST_RISK = (
    "meshcat has no authentication: anyone who can reach that address can open and drive the viewer (see the walk, "
    "use its controls, send the server messages over its WebSocket)"
)

_T = TypeVar("_T")


def check_host(host: object) -> str:
    """The IP address to serve the viewer on, for ``host``: an IP literal (returned in its canonical form) or
    ``localhost`` (127.0.0.1); anything else, host names included, raises :class:`InvalidHost`."""
    if not isinstance(host, str):
        raise InvalidHost(host)
    if host.strip().lower() == "localhost":
        return DEFAULT_HOST
    try:
        address = ipaddress.ip_address(host.strip())
    except ValueError:
        raise InvalidHost(host) from None
    if address.version == 6 and address.scope_id:
        raise InvalidHost(host)  # a zone index (fe80::1%eth0) cannot be put in the viewer's URL
    return str(address)


def is_loopback(host: str) -> bool:
    """Is ``host`` (an address :func:`check_host` accepted) reachable from this machine only?"""
    return ipaddress.ip_address(host).is_loopback


def _die_with_parent() -> None:
    """In the server child (Linux): get SIGTERM when the Python process that started it dies, whatever killed it."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1


def _start_server(timeout: float, host: str = DEFAULT_HOST) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start ``python -u naodyn/viz/_meshcat_server.py --host HOST`` and keep its process handle from the start.

    Returns the process, the ZMQ URL and the web URL it prints. (meshcat's own starter registers the kill only at
    ``atexit`` after the server has answered, so an interrupt during start-up would orphan the server.)
    """
    command = [sys.executable, "-u", str(_LAUNCHER), "--host", host, "--parent", str(os.getpid())]
    proc = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,  # it logs every browser connection there; an unread pipe would fill and stall it
        start_new_session=True,  # Ctrl-C in a terminal reaches Python, which then stops the server itself
        # only prctl(2) runs between fork and exec: safe with threads, unlike arbitrary Python code
        preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,  # noqa: PLW1509
    )
    try:
        zmq_url, web_url = _read_urls(proc, timeout)
    except BaseException:
        _stop(proc)
        raise
    return proc, zmq_url, web_url


def _read_urls(proc: subprocess.Popen[bytes], timeout: float) -> tuple[str, str]:
    """The two URLs the server prints on start-up (``zmq_url=...`` then ``web_url=...``); the reader thread then keeps
    draining the server's stdout, so a long live session can never block on a full pipe."""
    result: dict[str, str] = {}
    found = threading.Event()

    def read() -> None:
        for raw in iter(proc.stdout.readline, b""):  # type: ignore[union-attr]
            line = raw.decode("utf-8", "replace").strip()
            if line.startswith("zmq_url="):
                result["zmq"] = line.split("=", 1)[1]
            elif line.startswith("web_url="):
                result["web"] = line.split("=", 1)[1]
                found.set()
            elif line.startswith("error=") and not found.is_set():
                result["error"] = line.split("=", 1)[1]
        found.set()  # end of output: the server exited

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    found.wait(timeout)
    if "web" not in result:
        if "error" in result:
            raise MeshcatError(f"the meshcat server did not start: {result['error']}")
        detail = (
            f"did not start within {timeout:.0f} s" if proc.poll() is None else f"exited with code {proc.returncode}"
        )
        raise MeshcatError(f"the meshcat server {detail}")
    return result["zmq"], result["web"]


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """Kill the server process and reap it; close its pipes."""
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for pipe in (proc.stdout, proc.stderr):
        if pipe is not None:
            pipe.close()


class MeshcatSession:
    """A meshcat server subprocess owned by naodyn and a ``meshcat.Visualizer`` connected to it.

    Use it as a context manager or call :meth:`close`; the server is also stopped at interpreter exit and, on
    Linux, when the Python process dies of a signal (precisely: when the thread that opened the session ends, so
    open a long-lived session from the main thread). While a session is open in the main thread, SIGTERM raises
    ``SystemExit`` (if no other handler was installed), so ``finally`` blocks run and the server is stopped.

    The viewer (its page and WebSocket) is served on ``host``, by default 127.0.0.1: this machine only. Another
    address (an IP literal, or ``localhost`` for 127.0.0.1; see :func:`check_host`), e.g. ``0.0.0.0`` for every
    interface, exposes it to whoever can reach that address: meshcat has no authentication, so anyone there can open
    and drive the viewer (see the walk, use its controls, send the server messages over its WebSocket). The ZMQ
    socket naodyn sends the scene through, with which one could rewrite the scene, is bound to 127.0.0.1 whatever
    ``host`` is. A bad ``host`` raises :class:`InvalidHost` before any process starts; an address this machine
    cannot listen on raises :class:`~naodyn.errors.MeshcatError`.
    """

    def __init__(self, timeout: float = SERVER_TIMEOUT, host: str = DEFAULT_HOST):
        self.host = check_host(host)
        self.timeout = timeout
        self._proc, zmq_url, self.url = _start_server(timeout, self.host)
        self._previous_sigterm: Callable[[int, FrameType | None], Any] | int | None = None
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL; callers decide what to print
                self.visualizer = meshcat.Visualizer(zmq_url=zmq_url)
            self.visualizer.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
            self._catch_sigterm()
        except BaseException:
            self.close()
            raise
        atexit.register(self.close)

    @property
    def pid(self) -> int:
        """Process id of the meshcat server."""
        return self._proc.pid

    def request(self, what: str, call: Callable[[], _T]) -> _T:
        """``call()``, which talks to the server; a server that does not answer raises :class:`MeshcatError`."""
        try:
            return call()
        except zmq.Again as exc:
            raise MeshcatError(f"the meshcat server did not answer {what} within {self.timeout:.0f} s") from exc

    def _catch_sigterm(self) -> None:
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
            self._previous_sigterm = signal.signal(signal.SIGTERM, _exit_on_sigterm)

    def close(self) -> None:
        """Disconnect and terminate the server (idempotent)."""
        visualizer = getattr(self, "visualizer", None)
        if visualizer is not None:
            visualizer.window.zmq_socket.close(linger=0)
            self.visualizer = None
        if self._previous_sigterm is not None:
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGTERM, self._previous_sigterm)
            self._previous_sigterm = None
        _stop(self._proc)
        atexit.unregister(self.close)

    def __enter__(self) -> MeshcatSession:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.visualizer is None else f"server pid {self.pid}"
        return f"<naodyn MeshcatSession {self.url} ({state})>"


def _exit_on_sigterm(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)
