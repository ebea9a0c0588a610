"""What a person looks at: the HTML report (:mod:`.html`) and the meshcat scenes (:mod:`.scene`).

The submodules are imported on demand: meshcat loads only when a scene is made
(the report draws its charts as SVG and needs no matplotlib). The names of
``__all__`` are there too, each loaded from its module when first asked for.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "SceneSource": "calibration_scene",
    "make_scene": "calibration_scene",
    "scene_source": "calibration_scene",
    "write_run_scene": "calibration_scene",
    "write_scene_html": "calibration_scene",
    "ReportSource": "html",
    "table8_html": "html",
    "write_report": "html",
    "Scene": "scene",
    "VIEWER_HOST": "scene",
    "close_viewer": "scene",
    "open_viewer": "scene",
    "urdf_only_lines": "urdf_section",
    "urdf_only_section": "urdf_section",
}


def __getattr__(name: str) -> Any:
    """A name of ``__all__``, imported from its module on first use."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


__all__ = [
    "ReportSource",
    "Scene",
    "SceneSource",
    "VIEWER_HOST",
    "close_viewer",
    "make_scene",
    "open_viewer",
    "scene_source",
    "table8_html",
    "urdf_only_lines",
    "urdf_only_section",
    "write_report",
    "write_run_scene",
    "write_scene_html",
]
