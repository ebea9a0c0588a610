"""The mdhcal version: the one place it is written (pyproject.toml reads it from here).

A literal, not ``importlib.metadata.version("mdhcal")``: that import costs more
than the rest of ``mdhcal --version``, and a source tree has no metadata.
"""

from __future__ import annotations

__version__ = "0.8.0"

__all__ = ["__version__"]
