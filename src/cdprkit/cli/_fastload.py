"""Load cdprkit's cached kernels without setting up numba's compiler: the start-up of a command.

Before numba loads a function from its disk cache, ``Cache.load_overload`` calls
``target_context.refresh()``, which imports every typing and lowering registry of numba (the
``numba.np`` array, linear-algebra and random implementations, ``numba.cpython``, ...;
``numba.np.linalg`` imports ``scipy.linalg``) and installs them into the typing and target
contexts. Compiling needs them; turning cached machine code back into a callable does not:
that needs the target context itself (created with the dispatcher, it installs numba's C
helpers and the C math functions), the NRT (numba's allocator, for kernels that allocate),
and the symbols a registry module adds to LLVM's symbol table when imported (only
``numba.cpython.hashing``, the hash secret). On this machine ``refresh()`` took about a third
of a one-pose ``cdpr ik`` process (``benchmarks/bench_cli.py``).

:func:`fast_cache_loads` loads cdprkit's kernels (functions of ``cdprkit.*`` modules) with
those three only, and any other function the numba way. The machine code is the same cached
object code either way, so every result is the same. Nothing else changes: a cache miss
compiles through numba's compiler, which refreshes the contexts itself
(``CompilerBase.__init__``), and a load that fails for any reason is retried the numba way.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any


def _fast_loader(original: Callable[..., Any]) -> Callable[..., Any]:
    """``Cache.load_overload`` that skips ``refresh()`` for cdprkit's kernels."""
    from numba.core.runtime import rtsys

    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        func = getattr(self, "_py_func", None)
        if not str(getattr(func, "__module__", "")).startswith("cdprkit."):
            return original(self, sig, target_context)
        try:
            import numba.cpython.hashing  # noqa: F401 - adds the hash-secret symbols

            rtsys.initialize(target_context)
            with self._guard_against_spurious_io_errors():
                return self._load_overload(sig, target_context)
        except Exception:  # any failure: the numba way, which raises its own error
            return original(self, sig, target_context)

    load_overload.__wrapped__ = original  # type: ignore[attr-defined]
    return load_overload


@contextlib.contextmanager
def fast_cache_loads() -> Iterator[None]:
    """Within the block, cdprkit's cached kernels load without numba's compiler set-up.

    Restores numba's loader on exit (the patch is of ``numba.core.caching.Cache``, so it
    applies to every cached dispatcher of the process while the block runs; the CLI holds it
    around one command). If this numba lacks the methods the fast path relies on, the block
    changes nothing.
    """
    from numba.core import caching

    cls = caching.Cache
    original = cls.__dict__.get("load_overload")
    if (original is None or getattr(original, "__wrapped__", None) is not None
            or not hasattr(cls, "_load_overload")
            or not hasattr(cls, "_guard_against_spurious_io_errors")):
        yield  # unknown numba internals, or already inside a block
        return
    cls.load_overload = _fast_loader(original)
    try:
        yield
    finally:
        cls.load_overload = original
