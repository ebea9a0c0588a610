"""The files shipped with mdhcal: the nominal model of the heavy-load arm."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the model stage imports this module (default_model_path): no import of it at load time
    from .model.mdh import MdhTable

DATA_DIR = Path(__file__).parent / "data"


def default_model_path() -> Path:
    """The MD-H table of the heavy-load arm (KR210 R2700 class) shipped with mdhcal."""
    return DATA_DIR / "kr210_r2700.mdh.yaml"


def load_default_table() -> MdhTable:
    """The nominal MD-H table of the heavy-load arm."""
    from .model.mdh_yaml import load_mdh_yaml

    return load_mdh_yaml(default_model_path())


__all__ = ["DATA_DIR", "default_model_path", "load_default_table"]
