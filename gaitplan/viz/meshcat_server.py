"""A meshcat server process bound to one address, and a window that talks to it.

meshcat 0.3.2's own ``meshcat.Visualizer()`` starts a server whose web port
listens on every interface (0.0.0.0 and ::) and cannot be closed cleanly
(``Visualizer.close()`` raises). This module starts the same server code
(``meshcat.servers.zmqserver.ZMQWebSocketBridge``) in a child process whose
web port listens on ``host`` only (default 127.0.0.1) and whose ZeroMQ control
port always listens on 127.0.0.1. The child:

* with ``port=None`` takes the first free port from 7000 up and says which
  ports it skipped; with an explicit port that is in use it exits with a
  clear message (:class:`~gaitplan.exceptions.ViewerError` in the parent);
* ends when the parent process ends (it polls the parent's pid), so no
  server is left behind even if the parent is killed;
* ends on SIGTERM and SIGINT.

Run as ``python -m gaitplan.viz.meshcat_server --host H [--port P] --parent PID``
(the parent does this for you: :class:`MeshcatServer`).
"""

from __future__ import annotations

import argparse
import errno
import functools
import os
import selectors
import signal
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, field

from gaitplan.exceptions import ViewerError

#: First web port tried when none is given (meshcat's own default).
DEFAULT_PORT = 7000
#: How many ports from DEFAULT_PORT up are tried before giving up.
PORT_SEARCH = 100
#: Seconds to wait for the server process to report its URLs.
START_TIMEOUT = 30.0


def import_meshcat():
    """The ``meshcat`` package, imported without the DeprecationWarning that pyzmq raises
    when meshcat's server module imports ``zmq.eventloop.ioloop`` (meshcat 0.3.2; nothing
    of gaitplan's uses that module, and a user's warning filters are left as they were)."""
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore", message=r"zmq\.eventloop\.ioloop is deprecated", category=DeprecationWarning
        )
        import meshcat
        import meshcat.servers.zmqserver  # the module that warns
    return meshcat


# -- the child process ----------------------------------------------------------


def _bridge_class():
    """A ZMQWebSocketBridge whose web app listens on one address (imported lazily)."""
    import tornado.web

    ZMQWebSocketBridge = import_meshcat().servers.zmqserver.ZMQWebSocketBridge

    class _Bridge(ZMQWebSocketBridge):
        def __init__(self, web_host: str, port: int):
            self._web_host = web_host
            # host is the ZeroMQ address (127.0.0.1); the web app gets _web_host.
            super().__init__(zmq_url=None, host="127.0.0.1", port=port)
            shown = "127.0.0.1" if web_host in ("", "0.0.0.0", "::") else web_host
            if ":" in shown:
                shown = f"[{shown}]"
            self.web_url = f"http://{shown}:{self.fileserver_port}/static/"

        def make_app(self):
            app = super().make_app()
            app.listen = functools.partial(
                tornado.web.Application.listen, app, address=self._web_host
            )
            return app

    return _Bridge


def _serve(host: str, port: int | None, parent: int) -> int:
    """Body of the child process; returns its exit code."""
    import tornado.ioloop

    bridge_cls = _bridge_class()
    candidates = [port] if port is not None else range(DEFAULT_PORT, DEFAULT_PORT + PORT_SEARCH)
    skipped = []
    bridge = None
    for p in candidates:
        try:
            bridge = bridge_cls(host, p)
            break
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE and port is not None:
                print(f"error=port {p} on {host} is already in use", flush=True)
                return 2
            if exc.errno != errno.EADDRINUSE:  # a bad host, no permission, ...
                reason = exc.strerror or str(exc)
                print(f"error=cannot listen on {host} port {p} ({reason})", flush=True)
                return 2
            skipped.append(p)
    if bridge is None:
        last = DEFAULT_PORT + PORT_SEARCH - 1
        print(f"error=no free port in {DEFAULT_PORT}..{last} on {host}", flush=True)
        return 2
    if skipped:
        print(f"skipped={','.join(map(str, skipped))}", flush=True)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    # The bridge prints websocket events; the parent stops reading once started.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)

    loop = tornado.ioloop.IOLoop.current()

    def watch_parent() -> None:
        if os.getppid() != parent:
            loop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 500).start()

    def on_signal(signum, frame) -> None:
        loop.add_callback_from_signal(loop.stop)

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    loop.start()
    return 0


def _main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="meshcat server bound to one address")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=None)
    parser.add_argument("--parent", type=int, required=True)
    args = parser.parse_args(argv)
    return _serve(args.host, args.port, args.parent)


# -- the parent side ------------------------------------------------------------


@dataclass
class MeshcatServer:
    """A running meshcat server process (start it with :meth:`start`).

    Use it as a context manager, or call :meth:`stop`; either way the process
    is gone afterwards.

    Attributes:
        host: Address the web port listens on.
        port: The web port.
        web_url: URL to open in a browser.
        zmq_url: ZeroMQ control URL (always on 127.0.0.1).
        skipped: Ports that were in use and skipped (``port=None`` only).
    """

    host: str
    port: int
    web_url: str
    zmq_url: str
    skipped: tuple[int, ...]
    process: subprocess.Popen = field(repr=False)

    @classmethod
    def start(cls, host: str = "127.0.0.1", port: int | None = None) -> MeshcatServer:
        """Start a server on ``host``; ``port=None`` takes the first free one from 7000.

        Raises:
            ViewerError: The port is in use, the host cannot be bound, or the
                server did not start within START_TIMEOUT seconds.
        """
        if port is not None and not 0 < int(port) < 65536:
            raise ViewerError(f"--port {port} is not a TCP port (1..65535)")
        cmd = [sys.executable, "-m", "gaitplan.viz.meshcat_server", "--host", host]
        cmd += ["--parent", str(os.getpid())]
        if port is not None:
            cmd += ["--port", str(int(port))]
        proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            start_new_session=True,  # Ctrl-C in a terminal reaches the parent only
        )
        try:
            info = _read_start_lines(proc, START_TIMEOUT)
        except BaseException:
            _end(proc)
            raise
        web_url = info["web_url"]
        actual = int(web_url.rsplit(":", 1)[1].split("/", 1)[0])
        skipped = tuple(int(p) for p in info.get("skipped", "").split(",") if p)
        return cls(host, actual, web_url, info["zmq_url"], skipped, proc)

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return self.process.pid

    @property
    def running(self) -> bool:
        """True while the server process is alive."""
        return self.process.poll() is None

    def stop(self) -> None:
        """End the server process and wait for it (idempotent)."""
        _end(self.process)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _read_start_lines(proc: subprocess.Popen, timeout: float) -> dict[str, str]:
    """Read ``key=value`` lines from the child until it reports web_url."""
    info: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    buf = b""
    try:
        while "web_url" not in info:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ViewerError(f"the meshcat server did not start within {timeout:g} s")
            if not sel.select(left):
                continue
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:  # the child exited
                proc.wait()
                err = proc.stderr.read().decode(errors="replace").strip().splitlines()
                raise ViewerError(
                    "the meshcat server exited at start"
                    + (f": {err[-1]}" if err else f" (code {proc.returncode})")
                )
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                key, _, value = line.decode(errors="replace").strip().partition("=")
                if key == "error":
                    raise ViewerError(value)
                info[key] = value
    finally:
        sel.close()
    return info


def _end(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


class ZmqWindow:
    """The ``window`` of a ``meshcat.Visualizer`` that sends commands to a :class:`MeshcatServer`.

    Unlike meshcat's own ViewerWindow it prints nothing and times out instead of
    hanging when the server is gone.

    Args:
        server: The running server.
        timeout: Seconds to wait for each reply.
    """

    def __init__(self, server: MeshcatServer, timeout: float = 10.0):
        import zmq

        self.server = server
        self.web_url = server.web_url
        self._zmq = zmq
        self._context = zmq.Context.instance()
        self._socket = self._context.socket(zmq.REQ)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
        self._socket.connect(server.zmq_url)

    def send(self, command) -> None:
        """Send one meshcat command (anything with ``lower()``) and wait for the reply."""
        import umsgpack

        data = command.lower()
        try:
            self._socket.send_multipart(
                [data["type"].encode(), data["path"].encode(), umsgpack.packb(data)]
            )
            self._socket.recv()
        except self._zmq.error.Again:
            raise ViewerError(
                f"the meshcat server at {self.server.zmq_url} does not answer"
            ) from None

    def get_scene(self) -> str:
        """The server's static HTML of the current scene."""
        self._socket.send(b"get_scene")
        return self._socket.recv().decode("utf-8")

    def close(self) -> None:
        """Close the control socket (the server keeps running)."""
        self._socket.close()


if __name__ == "__main__":
    sys.exit(_main())
