"""Memory and C functions by address, inside compiled code.

The contact substeps read and write chipmunk's body in place and call ``cpSpaceStep``
(:mod:`cliffbot_env.sim.chipmunk`). Handing numba a NumPy view of the body and a ctypes
function made a call of the contact substeps cost about 11 us before its first substep (numba's
dispatcher types a ctypes function in Python at every call); with addresses, about 4 us
(``scripts/contact_rate.py``, docs/speed.md round 11). Addresses are plain integers,
which the dispatcher types at once; :func:`doubles` and :func:`call_step` turn them back into
the memory and the function, compiled as two instructions, interpreted (``NUMBA_DISABLE_JIT=1``)
through ctypes. Nothing is stored: the caller reads the addresses for each call, so a copied
env never reaches a stale body.
"""

from __future__ import annotations

import ctypes
from typing import Any

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, overload

_STEP = ctypes.CFUNCTYPE(None, ctypes.c_size_t, ctypes.c_double)


def doubles(address: int) -> Any:
    """The float64 memory at ``address`` as a pointer, for ``numba.carray``."""
    return ctypes.cast(address, ctypes.POINTER(ctypes.c_double))


def call_step(function: int, target: int, dt: float) -> None:
    """Call the C function ``void f(void *target, double dt)`` at address ``function`` on
    ``target`` (an address): ``cpSpaceStep(space, dt)``."""
    _STEP(function)(target, dt)


@intrinsic
def _doubles(typingctx, address):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.DoubleType().as_pointer())

    return types.CPointer(types.float64)(address), codegen


@intrinsic
def _call_step(typingctx, function, target, dt):
    def codegen(context, builder, signature, args):
        f, space, h = args
        void_p = ir.IntType(8).as_pointer()
        step = ir.FunctionType(ir.VoidType(), [void_p, ir.DoubleType()])
        builder.call(builder.inttoptr(f, step.as_pointer()), [builder.inttoptr(space, void_p), h])
        return context.get_dummy_value()

    return types.void(function, target, types.float64), codegen


@overload(doubles)
def _doubles_compiled(address):
    if isinstance(address, types.Integer):
        return lambda address: _doubles(address)
    return None


@overload(call_step)
def _call_step_compiled(function, target, dt):
    if isinstance(function, types.Integer) and isinstance(target, types.Integer):
        return lambda function, target, dt: _call_step(function, target, dt)
    return None
