"""A package's public names imported on first use (PEP 562).

``import cdprkit`` and its packages stay cheap: a command that needs one function imports
that function's module only (``cdpr ik`` does not import the FK solvers or the linkage
family's schema). A package declares ``{name: submodule}`` and installs the two module
hooks :func:`attach` returns::

    __getattr__, __dir__ = attach(__name__, {"ik": "inverse", ...}, globals())
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def attach(package: str, table: Mapping[str, str], namespace: dict[str, Any]
           ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of a package with lazily imported names.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : mapping of str to str
        Each public name and the submodule (relative to ``package``) that defines it.
    namespace : dict
        The package's ``globals()``: a name, once imported, is stored there, so the hook
        runs once per name.

    Returns
    -------
    (callable, callable)
        ``__getattr__(name)`` (an unknown name raises :class:`AttributeError` as Python
        does) and ``__dir__()`` (the names defined so far and ``__all__``).
    """

    def __getattr__(name: str) -> Any:
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__
