"""A COLLADA (.dae) mesh read strictly and cleared of every URL before the scene embeds it.

A DAE is XML: read by a lenient parser it can expand entities (a billion laughs), name an
external DTD, or point its textures at any URL, which the page would then fetch
(``<init_from>http://127.0.0.1:8765/beacon.png</init_from>``). Here it is parsed with lxml in
strict mode (no entities, no DTD, no network), and every reference that leaves the file is
emptied: image sources that are not ``data:`` URIs and ``url`` attributes that do not point
inside the document (``#id``). The scene then draws the geometry without those textures.
"""

from __future__ import annotations

from pathlib import Path

MAX_BYTES = 64_000_000  # the scene's limit on one mesh file


class UnsafeDae(ValueError):
    """A .dae file the scene does not embed; the message says why (for the scene's note)."""


def clean_dae(path: str | Path) -> tuple[str, int]:
    """The DAE's XML with every outside reference removed, and how many were removed.

    Raises:
        UnsafeDae: when the file cannot be read, is not well-formed XML, declares entities or a
            DTD, or is not a COLLADA document.
    """
    from lxml import etree

    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise UnsafeDae(f"cannot be read ({err.strerror or err})") from err
    if len(data) > MAX_BYTES:
        raise UnsafeDae(f"is {len(data) / 1e6:.0f} MB (at most {MAX_BYTES / 1e6:.0f} MB are embedded)")
    parser = etree.XMLParser(recover=False, resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        root = etree.fromstring(data, parser=parser)
    except etree.XMLSyntaxError as err:
        raise UnsafeDae(f"is not well-formed XML (line {err.lineno})") from err
    docinfo = root.getroottree().docinfo
    if docinfo.internalDTD is not None or docinfo.system_url or docinfo.public_id:
        raise UnsafeDae("has a DOCTYPE (entities and DTDs are not read)")
    if etree.QName(root).localname != "COLLADA":
        raise UnsafeDae(f"is not a COLLADA document (its root is <{etree.QName(root).localname}>)")
    removed = 0
    for element in root.iter():
        if not isinstance(element.tag, str):
            continue
        source = (element.text or "").strip()
        if _in_image(element) and source and not source.startswith("data:"):  # an image file or URL
            element.text, removed = "", removed + 1
        url = element.get("url")
        if url is not None and not url.startswith("#"):
            element.set("url", "#")
            removed += 1
    return etree.tostring(root, encoding="unicode"), removed


def _in_image(element) -> bool:
    """An ``<init_from>`` (or COLLADA 1.5's ``<ref>``) of an ``<image>``: the texture's source."""
    from lxml import etree

    if etree.QName(element).localname not in ("init_from", "ref"):
        return False
    return any(isinstance(a.tag, str) and etree.QName(a).localname == "image" for a in element.iterancestors())
