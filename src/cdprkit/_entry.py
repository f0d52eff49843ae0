"""``FastCall``: call a numba kernel without the dispatcher once it is compiled.

A call through a numba dispatcher types every argument (``typeof``) to pick a compiled
signature, a sizeable part of a one-pose call of nine arguments such as ``ck.ik``'s kernel
(the ``kinematics.ik_one_pose`` rows of ``benchmarks/RESULTS.md``). The one-pose fast paths
of the public API have already checked the type of every argument they pass (float64,
C-contiguous, the right shape, the robot's own constant arrays), so after the first call
they can call the compiled function's native entry point directly, which only unboxes the arguments.

The native entry does not check types: an argument of another dtype, layout or number of
dimensions than the signature's would be read as if it had them. Use it only behind such
checks, for arrays the kernel reads (a read-only input is read the same way) or writes (the
caller's fresh outputs).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def entry(dispatcher: Any) -> Callable[..., Any] | None:
    """The native entry point of ``dispatcher``'s one compiled signature, or None when it
    has none yet or several (then the caller keeps calling the dispatcher)."""
    overloads = dispatcher.overloads
    if len(overloads) != 1:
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
