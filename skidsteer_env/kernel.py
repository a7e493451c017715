"""Compiled kernels: numba's ``njit`` with an on-disk cache that cannot go stale.

numba's ``cache=True`` keys a compiled function on the content of the file that defines it
(its "source stamp"), not on the files of the functions it calls or of the module constants it
reads: edit a callee in ``force_slip.py`` and the tire kernel in ``tire.py`` keeps loading the
machine code compiled against the old callee (numba issue #1833). Every kernel of this package
is therefore declared with :func:`kernel`, whose cache is stamped with one hash over every
Python source file of its package tree: any edit anywhere in the tree recompiles every kernel
of the tree once (about 15 s for this package), and a cache can never disagree with the source.

A kernel called every substep with the same buffers pays numba's unboxing of each argument at
each call (~45 ns an array); :func:`pack` hands it a tuple of them as one argument instead.

A kernel that reads a few numbers out of PyBullet's answers (tuples of floats, some of them
nested) would pay numba's unboxing of every float in them, the ones it never reads included:
:func:`tuple_float` and :func:`tuple_item` read a tuple's items through CPython's own calls
instead, the tuple given by its address (``id(t)``; the caller holds it while the kernel runs).
The other way, :func:`list_set_float` writes a number into a Python list the caller keeps (the
lists of numbers PyBullet takes), :func:`list_item` finds a nested one. :func:`fma` is the fused
multiply-add, for the products a BLAS kernel computes with one.

The locator is numba's in-tree one (``__pycache__`` beside the source) with that stamp; it
applies only to files under registered roots (this package, or another one registered with
:func:`register_kernel_root`, e.g. a user's effect library), so other numba users in the same
process keep numba's own behaviour.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from llvmlite import ir
from numba import njit, types
from numba.core.caching import CacheImpl, InTreeCacheLocator
from numba.experimental import structref
from numba.extending import intrinsic, overload

_ROOTS: list[Path] = []


def register_kernel_root(path: str | os.PathLike) -> None:
    """Stamp the kernels of every Python file under ``path`` (a package folder) with the hash
    of that whole tree. Call it before the first :func:`kernel` of the tree is decorated."""
    root = Path(path).resolve()
    if root not in _ROOTS:
        _ROOTS.append(root)
        _ROOTS.sort(key=lambda p: len(p.parts), reverse=True)  # innermost root first


@functools.cache
def tree_stamp(root: Path) -> str:
    """SHA-256 over the relative paths and contents of every ``*.py`` file under ``root``."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def _root_of(py_file: str) -> Path | None:
    path = Path(py_file).resolve()
    for root in _ROOTS:
        if path.is_relative_to(root):
            return root
    return None


class TreeStampedLocator(InTreeCacheLocator):
    """numba's ``__pycache__`` locator, its freshness stamp the hash of the whole source tree."""

    def __init__(self, py_func: Callable, py_file: str, root: Path) -> None:
        super().__init__(py_func, py_file)
        self._root = root

    def get_source_stamp(self) -> str:
        return tree_stamp(self._root)

    @classmethod
    def from_function(cls, py_func: Callable, py_file: str) -> TreeStampedLocator | None:
        root = _root_of(py_file)
        if root is None or not os.path.exists(py_file):
            return None
        self = cls(py_func, py_file, root)
        try:
            self.ensure_cache_path()
        except OSError:
            return None  # read-only install: numba falls back to its user-wide cache
        return self


if TreeStampedLocator not in CacheImpl._locator_classes:
    CacheImpl._locator_classes.insert(0, TreeStampedLocator)
register_kernel_root(Path(__file__).parent)


def kernel(func: Callable | None = None, **options: Any) -> Any:
    """``numba.njit(cache=True, **options)`` with the tree-stamped cache (see module docs);
    use as ``@kernel`` or ``@kernel(...)``."""
    options.setdefault("cache", True)
    if func is None:
        return njit(**options)
    return njit(**options)(func)


def entry_point(dispatcher: Any, args: tuple) -> Callable:
    """The compiled function ``dispatcher`` runs for ``args`` (compiled or loaded already),
    called without its dispatch.

    numba's dispatcher types every argument at every call, and a structured array goes through
    its Python ``typeof`` (~0.3 us each); a kernel called every substep with the same buffers
    skips that by calling this. Its arguments must keep the types of ``args``: nothing checks
    them any more."""
    signature = tuple(dispatcher.typeof_pyval(a) for a in args)
    return dispatcher.overloads[signature].entry_point


class Direct:
    """A kernel called again and again with arguments of unchanging types (a simulator's own
    buffers, PyBullet's tuples of one body): the first :attr:`call` goes through numba's
    dispatcher, later ones straight to the compiled function (:func:`entry_point`)."""

    __slots__ = ("call", "dispatcher")

    def __init__(self, dispatcher: Any) -> None:
        self.dispatcher = dispatcher
        self.call: Callable = self._first

    def _first(self, *args: Any) -> Any:
        result = self.dispatcher(*args)
        self.call = entry_point(self.dispatcher, args)
        return result


@structref.register
class PackedType(types.StructRef):
    """numba's type of a :class:`Packed`: one field, ``values``, a tuple of fixed types."""

    def preprocess_fields(self, fields: Any) -> tuple:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class Packed(structref.StructRefProxy):
    """A tuple of arrays and numbers made once (:func:`pack`) and passed to compiled code as one
    argument: unboxing it costs one pointer, however many arrays it holds (a kernel reads them
    as ``packed.values``; the arrays are the caller's, not copies)."""


structref.define_boxing(PackedType, Packed)


def _new_packed(values):  # (no annotations: numba compares the overload's signature)
    raise NotImplementedError("compiled code only (pack)")


@overload(_new_packed)
def _new_packed_impl(values):
    packed_type = PackedType([("values", values)])

    def impl(values):  # pragma: no cover - compiled
        packed = structref.new(packed_type)
        packed.values = values
        return packed

    return impl


@kernel
def pack(values):
    """The tuple ``values`` as a :class:`Packed` (compiled and cached per tuple type)."""
    return _new_packed(values)


def _tuple_getitem(context: Any, builder: Any, address: Any, index: Any) -> tuple[Any, Any]:
    """CPython's ``PyTuple_GetItem`` of the tuple at ``address`` (a borrowed reference), and
    numba's Python API object of ``builder``."""
    pyapi = context.get_python_api(builder)
    tup = builder.inttoptr(address, pyapi.pyobj)
    fnty = ir.FunctionType(pyapi.pyobj, [pyapi.pyobj, pyapi.py_ssize_t])
    getitem = pyapi._get_function(fnty, name="PyTuple_GetItem")
    return builder.call(getitem, [tup, index]), pyapi


@intrinsic
def tuple_float(typingctx, address, index):
    """Item ``index`` of the tuple at ``address`` (``id(t)``, an int) as a float (CPython's
    ``PyFloat_AsDouble``): what unboxing it would give, without unboxing the rest of it."""

    def codegen(context, builder, signature, args):
        item, pyapi = _tuple_getitem(context, builder, *args)
        return pyapi.float_as_double(item)

    return types.float64(types.intp, types.intp), codegen


@intrinsic
def tuple_item(typingctx, address, index):
    """The address of item ``index`` of the tuple at ``address`` (for :func:`tuple_float` of a
    nested tuple; the outer tuple holds it)."""

    def codegen(context, builder, signature, args):
        item, _ = _tuple_getitem(context, builder, *args)
        return builder.ptrtoint(item, context.get_value_type(types.intp))

    return types.intp(types.intp, types.intp), codegen


def _list_call(context: Any, builder: Any, name: str, address: Any, index: Any,
               item: Any = None) -> tuple[Any, Any]:  # fmt: skip
    """CPython's ``PyList_GetItem`` (``item`` None) or ``PyList_SetItem`` of the list at
    ``address``, and numba's Python API object of ``builder``."""
    pyapi = context.get_python_api(builder)
    lst = builder.inttoptr(address, pyapi.pyobj)
    if item is None:
        fnty = ir.FunctionType(pyapi.pyobj, [pyapi.pyobj, pyapi.py_ssize_t])
        return builder.call(pyapi._get_function(fnty, name=name), [lst, index]), pyapi
    fnty = ir.FunctionType(ir.IntType(32), [pyapi.pyobj, pyapi.py_ssize_t, pyapi.pyobj])
    return builder.call(pyapi._get_function(fnty, name=name), [lst, index, item]), pyapi


@intrinsic
def list_item(typingctx, address, index):
    """The address of item ``index`` of the list at ``address`` (a nested list; the outer one
    holds it), 0 if there is none (CPython's error is then set: the caller must not go on)."""

    def codegen(context, builder, signature, args):
        item, _ = _list_call(context, builder, "PyList_GetItem", *args)
        return builder.ptrtoint(item, context.get_value_type(types.intp))

    return types.intp(types.intp, types.intp), codegen


@intrinsic
def list_set_float(typingctx, address, index, value):
    """Item ``index`` of the list at ``address`` (``id(l)``, a list the caller keeps) becomes
    the Python float ``value`` (the one it held is released)."""

    def codegen(context, builder, signature, args):
        pyapi = context.get_python_api(builder)
        number = pyapi.float_from_double(args[2])  # (a new reference: the list takes it)
        _list_call(context, builder, "PyList_SetItem", args[0], args[1], number)
        return context.get_dummy_value()

    return types.none(types.intp, types.intp, types.float64), codegen


@intrinsic
def fma(typingctx, a, b, c):
    """``a * b + c`` rounded once (IEEE fused multiply-add, LLVM's ``llvm.fma``: the CPU's
    instruction, or an exact software one where it has none), float64."""

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return types.float64(types.float64, types.float64, types.float64), codegen
