"""A package's names imported on first use (PEP 562), so that importing it loads no stage it does not need.

``mdhcal``, ``mdhcal.workflow`` and ``mdhcal.report`` export curated names whose modules
pull in numpy, Pinocchio or meshcat; ``mdhcal --help`` must not pay for them. Each
package keeps a table of where its names live and takes its module ``__getattr__`` and
``__dir__`` from :func:`lazy_names`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Collection, Mapping
from typing import Any


def lazy_names(
    package: str, homes: Mapping[str, str], namespace: dict[str, Any], submodules: Collection[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``.

    Args:
        package: The package's ``__name__``.
        homes: Each exported name and its module in the package, ``module`` or ``module:name``
            where it is exported under another name.
        namespace: The package's ``globals()``: a name, once imported, is stored there.
        submodules: Names that are the package's own subpackages (``mdhcal.model`` after a
            bare ``import mdhcal``).
    """

    def __getattr__(name: str) -> Any:
        """A name of ``__all__``, imported from its module on first use."""
        if name in submodules:
            return importlib.import_module(f"{package}.{name}")
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, _, attribute = home.partition(":")
        value = getattr(importlib.import_module(f"{package}.{module}"), attribute or name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *namespace.get("__all__", ())})

    return __getattr__, __dir__


__all__ = ["lazy_names"]
