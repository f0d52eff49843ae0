"""``FastCall``: call a numba kernel without the dispatcher once it is compiled.

A call through a numba dispatcher types every argument (``typeof``) to pick a compiled
signature, a sizeable part of a one-pose call of nine arguments such as ``ck.ik``'s kernel
(the ``kinematics.ik_one_pose`` rows of ``benchmarks/RESULTS.md``). The one-pose fast paths
of the public API have already checked the type of every argument they pass (float64,
C-contiguous, the right shape, the robot's own constant arrays), so after the first call
they can call the compiled function's native entry point directly, which only unboxes the arguments.

The native entry unboxes each argument as its signature says and checks almost nothing: an
array's item size is checked, but not its dtype, layout or flags (an int64 array in a float64
slot is read as float64 bits, a strided array as if contiguous, an extra dimension writes past
the array struct); scalars are converted (``PyObject_IsTrue`` for a boolean, ``int`` and
``float`` for numbers; a ``none`` slot ignores its argument). So every argument must have
the first call's type: arrays checked in Python (dtype, shape, C-contiguity; a read-only
input the kernel only reads is read the same way), scalars converted (``bool(...)``,
``int(...)``, ``float(...)``), outputs fresh. Once switched, a ``FastCall`` stays on the entry
(a signature the dispatcher compiles later for another caller does not matter to it).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def entry(dispatcher: Any) -> Callable[..., Any] | None:
    """The native entry point of ``dispatcher``'s one compiled signature, or None when it
    has none yet or several (then the caller keeps calling the dispatcher)."""
    overloads = getattr(dispatcher, "overloads", None)  # none under NUMBA_DISABLE_JIT
    if overloads is None or len(overloads) != 1:
        return None
    return next(iter(overloads.values())).entry_point


class FastCall:
    """``call = FastCall(kernel)``; ``call.fn(*args)``: the dispatcher until it has compiled
    (or loaded from the disk cache) its one signature, then the native entry point.

    ``fn`` is a plain attribute, so the hot call costs one attribute lookup, no Python frame.
    """

    __slots__ = ("dispatcher", "fn")

    def __init__(self, dispatcher: Any) -> None:
        self.dispatcher = dispatcher
        self.fn: Callable[..., Any] = self._first

    def _first(self, *args: Any) -> Any:
        out = self.dispatcher(*args)
        fn = entry(self.dispatcher)
        if fn is not None:
            self.fn = fn
        return out
