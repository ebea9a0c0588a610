"""The meshcat server of the live viewer, listening on one address only.

meshcat 0.3.2's own server (``meshcat-server``, ``meshcat.servers.zmqserver``)
serves the viewer on every interface (0.0.0.0 and [::]); this one serves it
on ``--host`` (127.0.0.1 unless told otherwise) and keeps meshcat's command
socket (ZeroMQ) on 127.0.0.1. With ``--overlay FILE`` its page (``/static/``,
``/static/index.html``) is meshcat's with FILE's HTML (read at each request)
before ``</body>``: the scene's legend and pose control. It stops when it is killed or when the process
that started it (``--parent``) is gone.

It answers only requests whose ``Host`` is its own address and port (:func:`host_allowed`), and
its page carries a Content-Security-Policy that keeps it from fetching anything but its own
files: a page from another site whose name was rebound to 127.0.0.1 (DNS rebinding) gets a 403,
page and websocket alike (tornado then checks the websocket's ``Origin`` against that ``Host``).

:func:`start_server` runs it as ``python -m mdhcal.report._meshcat_server
--host H --parent PID`` and reads the ``zmq_url=...`` and ``web_url=...`` (or
``error=...``) lines it prints on stdout, as meshcat's server does;
:func:`stop_server` kills it. Only the standard library is imported at the top:
the parent imports this module too.
"""

from __future__ import annotations

import argparse
import atexit
import ipaddress
import os
import selectors
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

COMMAND_HOST = "127.0.0.1"  # meshcat's ZeroMQ command socket: never wider
PARENT_POLL_MS = 500
_PAGE = r"/static/(?:index\.html)?$"  # the viewer's page, which carries the overlay
STARTUP_TIMEOUT = 30.0  # [s]
# The live page loads meshcat's script from the server and talks to it over its websocket; nothing else.
LIVE_POLICY = (
    "default-src 'self'; script-src 'self' 'unsafe-inline' 'unsafe-eval'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; connect-src 'self' ws://{host} data: blob:; worker-src 'self' blob:"
)


def start_server(
    host: str, timeout: float = STARTUP_TIMEOUT, overlay: Path | None = None
) -> tuple[subprocess.Popen, str, str]:
    """Start the server in its own session; it is killed at exit if :func:`stop_server` was not called.

    Args:
        host: The address (or host name) the viewer listens on.
        overlay: A file whose HTML the page carries (read at each request), or None.
        timeout: How long to wait for the server to listen [s].

    Returns:
        The server process, the ZeroMQ URL of its command socket and the viewer's URL.

    Raises:
        OSError: when the server cannot listen on ``host`` or does not start in time.
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(Path(__file__).resolve().parents[2]), env.get("PYTHONPATH")]))
    command = [sys.executable, "-u", "-m", __name__, "--host", host, "--parent", str(os.getpid())]
    command += [] if overlay is None else ["--overlay", str(overlay)]
    proc = subprocess.Popen(
        command,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,  # Ctrl-C reaches mdhcal, which stops the server
    )
    try:
        values = _startup_lines(proc, timeout)
    except BaseException:
        stop_server(proc)
        raise
    atexit.register(stop_server, proc)
    if "error" in values:
        stop_server(proc)
        raise OSError(f"the meshcat server cannot listen on {host}: {values['error']}")
    return proc, values["zmq_url"], values["web_url"]


def stop_server(proc: subprocess.Popen) -> None:
    """Kill the server and reap it (nothing happens if it has already stopped)."""
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)
    if proc.stdout is not None:
        proc.stdout.close()


def _startup_lines(proc: subprocess.Popen, timeout: float) -> dict[str, str]:
    """``key=value`` lines of the server until ``web_url`` or ``error``; raw reads, so select sees every byte."""
    deadline = time.monotonic() + timeout
    buffer, values = b"", {}
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        while "web_url" not in values and "error" not in values:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                raise OSError(f"the meshcat server did not start within {timeout:.0f} s")
            chunk = os.read(proc.stdout.fileno(), 65536)
            if not chunk:
                raise OSError(f"the meshcat server exited at start (exit code {proc.wait(timeout=10)})")
            buffer += chunk
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                values[key] = value
    return values


def display_url(host: str, port: int) -> str:
    """The viewer's URL for a browser: a wildcard address becomes this machine's name, IPv6 gets brackets."""
    if host in ("", "0.0.0.0", "::"):
        host = socket.gethostname()
    else:
        try:
            if ipaddress.ip_address(host).version == 6:
                host = f"[{host}]"
        except ValueError:
            pass  # a host name
    return f"http://{host}:{port}/static/"


def host_allowed(header: str, host: str, port: int) -> bool:
    """Whether a request's ``Host`` header names this server: its address (or, for a wildcard, this
    machine's name), ``localhost`` for a loopback address, and its port."""
    names = {host.lower(), display_url(host, port).split("//", 1)[1].rsplit(":", 1)[0].strip("[]").lower()}
    try:
        if ipaddress.ip_address(host).is_loopback:
            names.add("localhost")
    except ValueError:
        pass  # a host name
    name, _, given = header.strip().lower().rpartition(":")
    return given == str(port) and name.strip("[]") in names


def serve(host: str, parent: int | None, overlay: Path | None = None) -> None:
    """Start the bridge on ``host``, print its URLs and run until stopped or orphaned."""
    import tornado.ioloop
    import tornado.netutil
    import tornado.routing
    import tornado.web
    from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, ZMQWebSocketBridge

    class _Page(tornado.web.RequestHandler):
        def get(self) -> None:
            page = (Path(VIEWER_ROOT) / VIEWER_HTML).read_text(encoding="utf-8")
            extra = overlay.read_text(encoding="utf-8") if overlay is not None else ""
            at = page.rfind("</body>")
            self.set_header("Cache-Control", "no-store, no-cache, must-revalidate, max-age=0")
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Content-Security-Policy", LIVE_POLICY.format(host=self.request.host))
            self.write(page[:at] + extra + page[at:])

    port = {}  # the web port, known once meshcat listens

    class _ForeignHost(tornado.routing.Matcher):
        def match(self, request):  # a rule for the requests to refuse
            return None if "web" in port and host_allowed(request.host or "", host, port["web"]) else {}

    class _Refused(tornado.web.RequestHandler):
        def prepare(self) -> None:
            self.set_status(403)
            self.finish("this viewer answers only requests addressed to it")

    for probe in tornado.netutil.bind_sockets(0, address=host):  # a clear error for an address not ours
        probe.close()

    class _Bridge(ZMQWebSocketBridge):
        def make_app(self):  # meshcat calls app.listen(port) with no address: every interface
            app = super().make_app()
            router = app.wildcard_router  # our page first, before meshcat's static files
            router.rules.insert(0, router.process_rule(tornado.routing.Rule(tornado.routing.PathMatches(_PAGE), _Page)))
            first = app.default_router  # every request, page or websocket, passes the Host check first
            first.rules.insert(0, first.process_rule(tornado.routing.Rule(_ForeignHost(), _Refused)))
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=host, **kwargs)
            return app

    bridge = _Bridge(host=COMMAND_HOST)
    bridge.web_url = display_url(host, bridge.fileserver_port)  # what `url` returns to the visualizer
    port["web"] = bridge.fileserver_port
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    sys.stdout = open(os.devnull, "w")  # nobody reads our stdout any more
    if parent is not None:

        def stop_if_orphaned() -> None:
            if os.getppid() != parent:
                tornado.ioloop.IOLoop.current().stop()

        tornado.ioloop.PeriodicCallback(stop_if_orphaned, PARENT_POLL_MS).start()
    bridge.run()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1", help="address the viewer listens on")
    parser.add_argument("--parent", type=int, help="stop when this process is no longer our parent")
    parser.add_argument("--overlay", type=Path, help="HTML file to put into the viewer's page")
    args = parser.parse_args(argv)
    try:
        serve(args.host, args.parent, args.overlay)
    except KeyboardInterrupt:
        pass
    except Exception as err:  # report why we could not start, on the line the parent reads
        print(f"error={type(err).__name__}: {err}", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
