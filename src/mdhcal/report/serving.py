"""The live viewer for as long as it is wanted: a scene served until Ctrl-C or SIGTERM.

:func:`serve` opens the meshcat viewer of a scene (:func:`mdhcal.report.scene.open_viewer`),
waits until the program is interrupted (Ctrl-C, or SIGTERM in the main thread),
and stops the server it started either way.
"""

from __future__ import annotations

import contextlib
import ipaddress
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .scene import Scene


def _nothing() -> None:
    pass


def is_loopback(host: str) -> bool:
    """Whether ``host`` (``localhost`` or an IP address) is this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def serve(
    scene: Scene, *, host: str | None = None, open_browser: bool = False, ready: Callable[[], None] = _nothing
) -> None:
    """Serve ``scene`` on ``host`` (default :data:`~mdhcal.report.scene.VIEWER_HOST`) until Ctrl-C or SIGTERM.

    Args:
        scene: The scene (:func:`mdhcal.view`).
        host: The address the viewer listens on.
        open_browser: Also open the viewer in the web browser.
        ready: Called once the viewer is up.
    """
    from .scene import VIEWER_HOST, close_viewer, open_viewer

    with _sigterm_stops():
        vis = open_viewer(scene, host=VIEWER_HOST if host is None else host, open_browser=open_browser)
        ready()
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM
            pass
        finally:
            close_viewer(vis)


class _Terminated(KeyboardInterrupt):
    """SIGTERM arrived: handled as Ctrl-C."""


@contextlib.contextmanager
def _sigterm_stops() -> Iterator[None]:
    """SIGTERM raises :class:`_Terminated` (so ``finally`` blocks run) while inside; the old handler after."""
    if threading.current_thread() is not threading.main_thread():  # signal handlers live in the main thread
        yield
        return

    def terminate(signum: int, frame: object) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one would cut the cleanup short
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


__all__ = ["is_loopback", "serve"]
