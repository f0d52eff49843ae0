"""``view2d`` and ``borrow``: free array views inside numba code.

Dependency-free (numba only), so every kernel module (kinematics, statics, dynamics,
control) can import it without import cycles; :mod:`cdprkit.dynamics._kernels` re-exports it.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils, ir_utils
from numba.core.imputils import impl_ret_borrowed, impl_ret_untracked
from numba.extending import intrinsic, overload
from numba.np.arrayobj import make_array, populate_array


def view2d(a, rows, cols):
    """``view2d(a, rows, cols)``: a C-contiguous (rows, cols) view of the 1-D contiguous
    array ``a`` (``a[:rows * cols].reshape((rows, cols))`` without the cost).

    numba's ``reshape`` calls a C helper (~20-50 ns per call, it cannot be optimised away);
    this builds the array struct directly (no call, no allocation). The caller guarantees
    ``rows * cols <= a.shape[0]`` (no check).
    In pure Python (a kernel's ``py_func`` twin) it is that ``reshape``.
    """
    return a[:rows * cols].reshape((rows, cols))


@intrinsic
def _view2d(typingctx, a, rows, cols):
    if not (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C"):
        return None
    if not (isinstance(rows, types.Integer) and isinstance(cols, types.Integer)):
        return None
    rt = types.Array(a.dtype, 2, "C")
    sig = rt(a, rows, cols)

    def codegen(context, builder, sig, args):
        src = make_array(sig.args[0])(context, builder, args[0])
        dst = make_array(rt)(context, builder)
        nr = context.cast(builder, args[1], sig.args[1], types.intp)
        nc = context.cast(builder, args[2], sig.args[2], types.intp)
        isz = context.get_constant(types.intp,
                                   context.get_abi_sizeof(context.get_data_type(a.dtype)))
        populate_array(dst, data=src.data, shape=cgutils.pack_array(builder, [nr, nc]),
                       strides=cgutils.pack_array(builder, [builder.mul(nc, isz), isz]),
                       itemsize=src.itemsize, meminfo=src.meminfo, parent=src.parent)
        return impl_ret_borrowed(context, builder, rt, dst._getvalue())

    return sig, codegen


def borrow(a):
    """``borrow(a)``: the array ``a`` without its owner (null meminfo and parent).

    numba reference-counts every array value (views included): each slice, row view and
    inlined-call argument costs an atomic increment and decrement (~5-10 ns each, the bulk
    of a small kernel's time). Views of a borrowed array carry no owner either, so LLVM
    drops their reference counting entirely. Same data, same numbers.

    Only inside a compiled kernel whose caller keeps ``a`` alive for the whole call, and the
    borrowed array (or a view of it) must not escape: never return it, store it, or box it
    to Python. In pure Python (a kernel's ``py_func`` twin) it returns ``a`` itself.
    """
    return a


@intrinsic
def _borrow(typingctx, a):
    if not isinstance(a, types.Array):
        return None
    sig = a(a)

    def codegen(context, builder, sig, args):
        arr = make_array(sig.args[0])(context, builder, args[0])
        arr.meminfo = cgutils.get_null_value(arr.meminfo.type)
        arr.parent = cgutils.get_null_value(arr.parent.type)
        return impl_ret_untracked(context, builder, sig.return_type, arr._getvalue())

    return sig, codegen


@overload(borrow, inline="always")
def _borrow_overload(a):
    if isinstance(a, types.Array):
        return lambda a: _borrow(a)
    return None


@overload(view2d, inline="always")
def _view2d_overload(a, rows, cols):
    if isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C":
        return lambda a, rows, cols: _view2d(a, rows, cols)
    return None


def _alias_of_first_arg(lhs, args, alias_map, arg_aliases):
    ir_utils._add_alias(lhs, args[0].name, alias_map, arg_aliases)


# numba's dead-code elimination (run after inlining) drops stores into arrays it believes
# are fresh locals; the results of these functions alias their first argument
for _f in (view2d, _view2d, borrow, _borrow):
    ir_utils.alias_func_extensions[(_f.__name__, __name__)] = _alias_of_first_arg
