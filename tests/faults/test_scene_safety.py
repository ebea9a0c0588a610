"""Class G: the scene never reaches the network (no URL of a mesh or texture fetched, a CSP that forbids it), and
the live viewer answers only requests addressed to it (DNS rebinding); class H: a hostile DAE is no crash."""

from __future__ import annotations

import base64
import http.client
import os
import re
import socket
import urllib.parse
from pathlib import Path

import pytest

from mdhcal.report._dae import UnsafeDae, clean_dae
from mdhcal.report._meshcat_server import host_allowed, start_server, stop_server
from mdhcal.report._scene_arms import drawable
from mdhcal.report._scene_overlay import STATIC_POLICY, insert_overlay

BEACON = "http://127.0.0.1:8765/beacon.png"
DAE = f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_images><image id="tex"><init_from>{BEACON}</init_from></image></library_images>
  <library_effects><effect id="e"><profile_COMMON>
    <newparam sid="s"><surface type="2D"><init_from>tex</init_from></surface></newparam>
  </profile_COMMON></effect></library_effects>
  <library_visual_scenes><visual_scene id="v"><node><instance_geometry url="http://evil.example/g.dae#g"/></node>
  </visual_scene></library_visual_scenes>
</COLLADA>
"""


def test_host_header_must_name_this_server() -> None:
    assert host_allowed("127.0.0.1:7000", "127.0.0.1", 7000)
    assert host_allowed("LOCALHOST:7000", "127.0.0.1", 7000)
    assert host_allowed("[::1]:7001", "::1", 7001)
    assert not host_allowed("evil.example:7000", "127.0.0.1", 7000)
    assert not host_allowed("127.0.0.1:7001", "127.0.0.1", 7000)
    assert not host_allowed("127.0.0.1", "127.0.0.1", 7000)
    assert not host_allowed("localhost:7000", "192.168.1.5", 7000)


def _request(host: str, port: int, header: str, extra: str = "") -> bytes:
    with socket.create_connection((host, port), timeout=10) as connection:
        connection.sendall(f"GET {'/' if extra else '/static/'} HTTP/1.1\r\nHost: {header}\r\n{extra}\r\n".encode())
        return connection.recv(4096)


def test_the_live_viewer_refuses_a_foreign_host() -> None:
    """A page of evil.example rebound to 127.0.0.1 gets a 403, for the page and for the websocket."""
    pytest.importorskip("meshcat")
    proc, _, web = start_server("127.0.0.1")
    try:
        url = urllib.parse.urlparse(web)
        key = base64.b64encode(os.urandom(16)).decode()
        upgrade = (
            f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
        )
        foreign = f"evil.example:{url.port}"
        assert _request(url.hostname, url.port, foreign).startswith(b"HTTP/1.1 403")
        origin = f"Origin: http://{foreign}\r\n"
        assert _request(url.hostname, url.port, foreign, upgrade + origin).startswith(b"HTTP/1.1 403")
        assert _request(url.hostname, url.port, url.netloc, upgrade + f"Origin: http://{url.netloc}\r\n").startswith(
            b"HTTP/1.1 101"
        )
        connection = http.client.HTTPConnection(url.hostname, url.port, timeout=10)
        connection.request("GET", "/static/")
        response = connection.getresponse()
        assert response.status == 200
        policy = response.getheader("Content-Security-Policy")
        assert "default-src 'self'" in policy and f"ws://{url.netloc}" in policy, policy
    finally:
        stop_server(proc)


def test_a_dae_loses_every_outside_reference(tmp_path) -> None:
    path = tmp_path / "part.dae"
    path.write_text(DAE, encoding="utf-8")
    text, removed = clean_dae(path)
    assert removed == 2 and BEACON not in text and "evil.example/g.dae" not in text
    assert "<init_from>tex</init_from>" in text  # the surface's reference to its image is no URL


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        ("this is not xml", "is not well-formed XML"),
        ('<!DOCTYPE c [<!ENTITY a "aaaa">]><COLLADA>&a;</COLLADA>', "has a DOCTYPE"),
        (
            '<!DOCTYPE c [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]><COLLADA>&b;</COLLADA>',
            "has a DOCTYPE",
        ),
        ("<COLLADA>&undefined;</COLLADA>", "is not well-formed XML"),
        ("<robot/>", "is not a COLLADA document"),
    ],
)
def test_a_hostile_dae_is_refused_with_a_reason(tmp_path, content, reason) -> None:
    path = tmp_path / "part.dae"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(UnsafeDae, match=reason):
        clean_dae(path)


def test_the_scene_draws_a_box_for_a_hostile_dae(tmp_path) -> None:
    from mdhcal.model.visuals import Visual

    path = tmp_path / "part.dae"
    path.write_text('<!DOCTYPE c [<!ENTITY a "x">]><COLLADA>&a;</COLLADA>', encoding="utf-8")
    visual = Visual("link_1_0", "link_1", "mesh", path, (1.0, 1.0, 1.0), (), None, None)
    (drawn,), notes = drawable((visual,))
    assert drawn.kind == "box" and "has a DOCTYPE" in notes[0], notes


def test_the_static_page_forbids_every_fetch() -> None:
    page = "<!DOCTYPE html><html><head><title>MeshCat</title></head><body><script>x()</script></body></html>"
    out = insert_overlay(page, "<div>overlay</div>")
    head = re.search(r"<head>(.*?)</head>", out, re.S).group(1)
    assert head.startswith(f'<meta http-equiv="Content-Security-Policy" content="{STATIC_POLICY}">')
    assert "default-src 'none'" in STATIC_POLICY and "http" not in STATIC_POLICY
    assert out.index("<div>overlay</div>") < out.index("</body>")


def _textured_box(path: Path) -> Path:
    """A DAE box trimesh writes, with an image whose source is the beacon URL."""
    import trimesh

    text = trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(file_type="dae").decode("utf-8")
    image = f'<library_images><image id="tex"><init_from>{BEACON}</init_from></image></library_images>'
    path.write_text(text.replace("<library_effects>", image + "<library_effects>", 1), encoding="utf-8")
    return path


def test_view_html_embeds_the_dae_without_its_url(calibrated, tmp_path) -> None:
    """``view --html`` with a URDF whose link 2 is that DAE: the mesh is embedded, its URL is not."""
    from mdhcal.resources import default_model_path

    from ..helpers import run

    mesh = _textured_box(tmp_path / "part.dae")
    assert clean_dae(mesh)[1] == 1
    urdf = default_model_path().with_name("kr210_r2700.urdf").read_text(encoding="utf-8")
    urdf = urdf.replace('<cylinder radius="0.12" length="0.18"/>', f'<mesh filename="{mesh}"/>', 1)
    (tmp_path / "robot.urdf").write_text(urdf, encoding="utf-8")
    page = tmp_path / "scene.html"
    code, _, err = run(
        "view",
        "--calibration",
        calibrated / "calibration.yaml",
        "--urdf",
        tmp_path / "robot.urdf",
        "--base-frame",
        "base_link",
        "--html",
        page,
        "-q",
    )
    assert code == 0, err
    text = page.read_text(encoding="utf-8")
    assert "Content-Security-Policy" in text and "beacon" not in text
    assert "a 5 cm box stands in" not in text  # the mesh itself is drawn
    # what is embedded (base64 msgpack in the page): the cleaned XML
    import meshcat.geometry as g

    from mdhcal.model.visuals import Visual
    from mdhcal.report._scene_arms import meshcat_object

    visual = Visual("link_2_0", "link_2", "mesh", mesh, (1.0, 1.0, 1.0), (), None, None)
    contents = meshcat_object(visual, g.MeshPhongMaterial()).geometry.contents
    assert "COLLADA" in contents and BEACON not in contents
