"""The meshcat server process of a :class:`~naodyn.viz.server.MeshcatSession`: ``python -u .../_meshcat_server.py``.

meshcat 0.3.2's own ``python -m meshcat.servers.zmqserver`` binds its ZMQ socket to 127.0.0.1 but has tornado listen
on every interface (``app.listen(port)`` without an address), and its command line has no option to change that. This
launcher runs meshcat's :class:`~meshcat.servers.zmqserver.ZMQWebSocketBridge` unchanged, except where its sockets
listen:

- the web server (the viewer page and its WebSocket) listens on ``--host`` only (default 127.0.0.1);
- the ZMQ command socket always listens on 127.0.0.1: the only client is the naodyn process that started the server,
  on this machine, and whoever reaches that socket can rewrite the scene.

It is run as a script, by its path, and imports only the standard library and meshcat: not ``naodyn`` (whose
import loads Pinocchio, most of a second), and not from the current directory or from ``naodyn/viz`` (the script's
folder, taken off ``sys.path`` first), so no module lying there can stand in for meshcat, tornado or zmq.

It prints the two lines meshcat's server prints (``zmq_url=...``, ``web_url=...``), or one ``error=...`` line and
exits with status 1 if it cannot listen on the address. ``--parent PID`` makes it exit at once if that process is no
longer its parent (it died before ``PR_SET_PDEATHSIG`` was set, the one gap of that mechanism). SIGTERM and SIGINT
stop it cleanly.
"""

from __future__ import annotations

import argparse
import functools
import ipaddress
import os
import signal
import socket
import sys
from types import FrameType
from typing import Any

if __name__ == "__main__" and sys.path and os.path.realpath(sys.path[0]) == os.path.dirname(os.path.realpath(__file__)):
    del sys.path[0]  # the script's folder, naodyn/viz: its modules (server, scene, ...) must not shadow others

from meshcat.servers.zmqserver import ZMQWebSocketBridge  # noqa: E402

#: The ZMQ command socket's address, whatever ``--host`` says.
ZMQ_HOST = "127.0.0.1"


def url_host(address: str) -> str:
    """``address`` as the host part of a URL: an IPv6 literal in brackets."""
    return f"[{address}]" if ipaddress.ip_address(address).version == 6 else address


class LoopbackCommandBridge(ZMQWebSocketBridge):
    """meshcat's bridge with its web server on ``address`` and its ZMQ socket on :data:`ZMQ_HOST`.

    meshcat builds its ZMQ URL and web URL from one ``host``; this passes the URL form of ``address`` as that host
    (so the printed web URL is right, brackets and all), binds tornado to ``address`` and moves the ZMQ socket to
    loopback. Port choice (the first free port from 7000 and from 6000) and everything else is meshcat's.
    """

    def __init__(self, address: str):
        self.address = address
        super().__init__(host=url_host(address))

    def make_app(self) -> Any:
        app = super().make_app()
        # meshcat calls app.listen(port[, ssl_options]) with no address, which tornado takes as "every interface"
        app.listen = functools.partial(app.listen, address=self.address)
        return app

    def setup_zmq(self, url: str) -> Any:
        # meshcat asks for tcp://<host>:<port>; keep its port choice, bind on loopback
        port = url.rsplit(":", 1)[1]
        return super().setup_zmq(f"tcp://{ZMQ_HOST}:{port}")


def _check_address(address: str) -> str | None:
    """Why this machine cannot listen on ``address`` (e.g. not one of its addresses), or None if it can."""
    family = socket.AF_INET6 if ipaddress.ip_address(address).version == 6 else socket.AF_INET
    try:
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.bind((address, 0))
    except OSError as exc:
        return f"cannot listen on {address}: {exc.strerror or exc}"
    return None


def _stop(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="_meshcat_server.py", description=__doc__.split("\n")[0])
    parser.add_argument("--host", default="127.0.0.1", help="IP address the web server listens on (default 127.0.0.1)")
    parser.add_argument("--parent", type=int, help="exit at once unless this process is the parent")
    args = parser.parse_args(argv)
    if args.parent is not None and os.getppid() != args.parent:
        return 1
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    try:
        problem = _check_address(args.host)
    except ValueError:
        problem = f"{args.host!r} is not an IP address"
    if problem is not None:
        print(f"error={problem}", flush=True)
        return 1
    try:
        bridge = LoopbackCommandBridge(args.host)
    except Exception as exc:  # any start-up failure becomes the one line the parent reports
        print(f"error={' '.join(str(exc).split()) or type(exc).__name__}", flush=True)
        return 1
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    bridge.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
