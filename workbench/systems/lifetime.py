"""What a Python LeafSystem needs so that a Diagram holding it can be freed (pydrake 1.51.1).

Three faults, none ours, each made every chapter's Diagram immortal, with its plant, scene
graph, tissue meshes and logs (tens of MB per run of a chapter, for the life of the process):

1. CPython 3.11 visits the `__dict__` of a Python subclass of a pybind11 `dynamic_attr` class
   twice in the collector's traversal (the subclass's `subtype_traverse` and pybind11's own
   traverse both visit the managed dict), so the dict never looks unreferenced and no cycle
   through it is ever collected; pydrake's `ref_cycle` annotations put every system in cycles
   with its builder, Diagram and ports. Declaring `__slots__ = ()` in every class between
   `LeafSystem` and the system stops Python from adding a dict of its own, so only pybind11
   visits pybind11's dict. tests/test_memory.py checks every workbench LeafSystem has it.
2. An output port's calc (or a cache entry's) is held by the C++ system as a strong reference
   the collector cannot see; a bound method or a lambda over `self` closes a cycle through
   C++ that no collector can break (Drake fixes vector output ports in 1.56, PR 24852).
   `weak_method` is the calc without that reference.
3. What pydrake returns by `reference_internal` (a body, a frame, a GeometryId read from a
   plant, the CacheEntry that `DeclareCacheEntry` returns) keeps its owner alive through
   pybind11's keep-alive list, which the collector cannot see either. A system that keeps one
   closes a cycle with the plant (or with itself) through the Diagram: keep plain indices and
   values (`int(body.index())`, `GeometryId.get_value()`, `CacheEntry.cache_index()`).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable


def weak_method(method: Callable) -> Callable:
    """`method`, a bound method of a system, as a callback that does not keep the system alive.

    The system owns the C++ object that holds the callback, so the system is alive whenever
    Drake calls it."""
    function = method.__func__
    system = weakref.ref(method.__self__)
    name = method.__qualname__

    def callback(*args):
        owner = system()
        if owner is None:
            raise RuntimeError(f"{name}: called after its system was freed")
        return function(owner, *args)

    callback.__qualname__ = f"weak_method({name})"
    return callback


__all__ = ["weak_method"]
