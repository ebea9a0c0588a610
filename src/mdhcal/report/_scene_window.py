"""A meshcat window without a server, for the static HTML file: meshcat's own bridge keeps the scene tree."""

from __future__ import annotations

from typing import Any


class OfflineWindow:
    """A meshcat window without a server: meshcat's bridge code keeps the scene tree and writes the HTML.

    ``send`` frames each command as meshcat's ``ViewerWindow.send`` does and
    hands it to ``ZMQWebSocketBridge.handle_zmq`` (:class:`_Bridge`), which
    answers into a reply box instead of a socket.
    """

    server_proc = None
    web_url = None

    def __init__(self) -> None:
        self._bridge = _Bridge()

    def send(self, command: Any) -> None:
        import umsgpack

        data = command.lower()
        reply = self._bridge.handle([data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)])
        if reply != b"ok":
            raise RuntimeError(f"meshcat refused a {data['type']} command: {reply!r}")

    def get_scene(self) -> str:
        return self._bridge.handle([b"get_scene"]).decode("utf-8")


class _Bridge:
    """The state ``ZMQWebSocketBridge.handle_zmq`` uses (tree, websocket_pool, zmq_socket), with no sockets."""

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.websocket_pool: set[object] = set()  # no viewer is connected
        self.zmq_socket = self
        self._reply = b""

    def handle(self, frames: list[bytes]) -> bytes:
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        self._reply = b""
        ZMQWebSocketBridge.handle_zmq(self, frames)
        return self._reply

    def send(self, reply: bytes) -> None:  # as zmq_socket
        self._reply = reply

    def forward_to_websockets(self, frames: list[bytes]) -> None:
        """Nothing to forward to."""
