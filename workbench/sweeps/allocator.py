"""The memory allocator of sweep workers: a third of a contact step's instructions are malloc.

A Drake discrete step allocates ~1,000 small blocks and frees them again (SAP rebuilds its
solver model every step); under glibc's malloc that is ~37 % of the instructions of a
chapter-1 Kelvin–Voigt step (callgrind). A worker process starts with an allocator chosen
for this, set in its environment before it starts:

* tcmalloc (`libtcmalloc_minimal.so.4`, Debian/Ubuntu package `libtcmalloc-minimal4`) when
  the system has it, via LD_PRELOAD: 0.63× the step time;
* else glibc's own thread cache made deep enough to hold a step's blocks
  (GLIBC_TUNABLES=glibc.malloc.tcache_count=65535): 0.80×.

Neither changes a number: the allocator decides where a block lives, not what is computed
in it (the final states of the benchmarked runs are bit-identical). WORKBENCH_MALLOC=system
keeps the workers on the allocator they would have had.
"""

from __future__ import annotations

import contextlib
import ctypes.util
import functools
import os
import sys
from collections.abc import Iterator

TCMALLOC = "libtcmalloc_minimal.so.4"
TCACHE = "glibc.malloc.tcache_count=65535"


def worker_environment(environ: dict | None = None) -> dict[str, str]:
    """The variables to set for a worker started from an environment `environ` (default:
    this process's): none on a platform other than Linux, with WORKBENCH_MALLOC=system, or
    when the environment already preloads an allocator."""
    env = os.environ if environ is None else environ
    if not sys.platform.startswith("linux") or env.get("WORKBENCH_MALLOC") == "system":
        return {}
    preload = env.get("LD_PRELOAD", "")
    if "malloc" in preload:  # the user chose one (tcmalloc, jemalloc, ...)
        return {}
    library = _tcmalloc()
    if library is not None:
        return {"LD_PRELOAD": f"{preload}:{library}" if preload else library}
    tunables = env.get("GLIBC_TUNABLES", "")
    if "tcache_count" in tunables:
        return {}
    return {"GLIBC_TUNABLES": f"{tunables}:{TCACHE}" if tunables else TCACHE}


@contextlib.contextmanager
def for_workers() -> Iterator[dict[str, str]]:
    """Within the block, processes started from this one get `worker_environment()`."""
    extra = worker_environment()
    before = {name: os.environ.get(name) for name in extra}
    os.environ.update(extra)
    try:
        yield extra
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


@functools.cache
def _tcmalloc() -> str | None:
    """The path of tcmalloc's shared library if the system has one."""
    for folder in ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64"):
        path = os.path.join(folder, TCMALLOC)
        if os.path.isfile(path):
            return path
    return ctypes.util.find_library("tcmalloc_minimal")  # a soname the loader finds, or None


__all__ = ["for_workers", "worker_environment"]
