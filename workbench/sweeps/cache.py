"""The case cache: every finished case of a sweep, stored under a key of what computed it.

A rerun of the same sweep or study takes its cases from here instead of simulating them, and
an interrupted one continues where it stopped (each case is stored as it finishes).

    from workbench.sweeps import cache
    with cache.use(cache.CaseCache.default()):      # what `workbench study` does
        study.run(out_dir, quick=True)               # its run_sweep calls read the setting
    run_sweep(fn, space, out, cache=cache.CaseCache(folder), fresh=True)   # explicitly

The key (`case_key`) is the SHA-256 of canonical JSON holding
    * the case function, as "module:qualname";
    * its params (swept and fixed) — tuples, arrays and numpy scalars tagged with their type,
      so only equal values of one type share a key;
    * the code's version and data: `workbench.__version__`, `data_digest()` (every data
      file of the installed package: scenarios, tunnels, models), the digest of the case
      function's own file when it lies outside the package, and the versions of Python,
      Drake, NumPy and SciPy.
The Python source is checked apart: an entry records every workbench source file that was
loaded in the process that computed it (`loaded_code`, name → SHA-256; code that ran was
loaded, so this covers all of it), and is served only while each of those files is
unchanged. An edit of one study therefore recomputes that study's cases and no other's,
while an edit of a module every chapter loads recomputes them all; a changed data file
recomputes everything. What a case function reads must be in its params or in those files
(a scenario file elsewhere on disk: its content or digest in the params).

An entry is `<folder>/<key[:2]>/<key>.json` (the key; the record: metrics, status, wall
time, pid and host; and a checksum of that payload) and, when the case
has a time series, `<key>.npz` beside it (its SHA-256 is in the JSON). Each file is written
to a temporary name and renamed, the .npz first, so a reader never sees half an entry; one
that fails any check (unreadable, truncated, another key inside, a wrong checksum) is
dropped and recomputed, never trusted. Floats keep every bit: metrics as JSON (Python's
shortest round-trip repr), series as float64 .npy arrays. Only "ok" cases are stored:
failures are recomputed next time.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.metadata
import importlib.util
import io
import json
import os
import platform
import re
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.errors import bad_value

FORMAT = 1
"""The entry layout; a change of it (or of the key's material) is a new number."""

DIGESTED_SUFFIXES = (".py", ".yaml", ".sdf", ".xml", ".vtk", ".obj")
"""The files of the package `code_digest` reads: its source, the scenarios and tunnels, the
models (and their meshes, should any ship)."""

_SUBPACKAGES = ("workbench.diagrams", "workbench.studies", "workbench.models")
_ENTRY_RE = re.compile(r"^[0-9a-f]{64}\.(json|npz)$")
_TEMP_RE = re.compile(r"^\.[0-9a-f]{64}\.(json|npz)\..+\.tmp$")
_SHARD_RE = re.compile(r"^[0-9a-f]{2}$")


class _Default:
    def __repr__(self) -> str:
        return "DEFAULT"


DEFAULT = _Default()
"""`run_sweep(cache=DEFAULT)`: whatever `use` set for this process (by default no cache)."""


@dataclass(frozen=True)
class CacheInfo:
    folder: Path
    entries: int
    bytes: int


class CaseCache:
    """Finished cases in `folder`, one entry per key; see the module docstring.

    Counters for what a command reports: `hits` (cases served), `misses` (looked up and not
    served: absent, corrupt, stale or a fresh run), `stored`, `corrupt` (entries dropped as
    broken), `stale` (entries dropped because a source file they ran has changed).
    """

    def __init__(self, folder: Path | str):
        if not isinstance(folder, (str, os.PathLike)):
            raise bad_value("cache folder", folder, "a folder path")
        self.folder = Path(folder)
        self.hits = self.misses = self.stored = self.corrupt = self.stale = 0

    @classmethod
    def default(cls) -> CaseCache:
        """The user's case cache: $WORKBENCH_CACHE/cases, else ~/.cache/workbench/cases."""
        from workbench.contact.meshes import cache_directory

        return cls(cache_directory("cases"))

    def __repr__(self) -> str:
        return f"CaseCache({str(self.folder)!r})"

    def key(self, fn: Callable, params: Mapping) -> str:
        return case_key(fn, params)

    def _paths(self, key: str) -> tuple[Path, Path]:
        shard = self.folder / key[:2]
        return shard / f"{key}.json", shard / f"{key}.npz"

    def load(self, key: str) -> dict | None:
        """The stored record of `key` (a `run_case` dict with "cached": True), or None when
        there is none or it fails a check (the broken entry is then removed)."""
        json_path, npz_path = self._paths(key)
        try:
            text = json_path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError):
            return self._drop(key)
        try:
            raw = _read_entry(key, text, npz_path)
        except Exception:  # noqa: BLE001 — any flaw makes the entry untrusted, not an error
            return self._drop(key)
        if not code_unchanged(raw["code"]):
            self.stale += 1
            return self._drop(key, corrupt=False)
        self.hits += 1
        return raw

    def _drop(self, key: str, *, corrupt: bool = True) -> None:
        self.corrupt += corrupt
        for path in self._paths(key):
            with contextlib.suppress(OSError):
                path.unlink()
        return None

    def store(self, key: str, record) -> None:
        """Stores an "ok" `CaseRecord` (anything else is ignored) under `key`, atomically."""
        if record.status != "ok":
            return
        json_path, npz_path = self._paths(key)
        json_path.parent.mkdir(parents=True, exist_ok=True)
        series = None
        if record.series is not None:
            names = list(record.series)
            buffer = io.BytesIO()
            arrays = [np.ascontiguousarray(record.series[n], dtype=np.float64) for n in names]
            np.savez(buffer, *arrays)
            data = buffer.getvalue()
            _write_atomic(npz_path, data)
            series = {"names": names, "sha256": hashlib.sha256(data).hexdigest()}
        payload = {
            "status": record.status,
            "metrics": record.metrics,
            "wall_time_s": record.wall_time_s,
            "pid": record.pid,
            "host": record.host,
            "series": series,
            "code": record.code,
        }
        entry = {
            "format": FORMAT,
            "key": key,
            "checksum": _checksum(payload),
            "payload": payload,
        }
        text = json.dumps(entry, allow_nan=True, indent=1)
        _write_atomic(json_path, text.encode("utf-8"))
        if series is None:  # a series left by an earlier entry of the key is not this one's
            with contextlib.suppress(OSError):
                npz_path.unlink()
        self.stored += 1

    def _files(self) -> Iterator[Path]:
        """The cache's own files (entries and temporary files), nothing else in the folder."""
        if not self.folder.is_dir():
            return
        for shard in self.folder.iterdir():
            if not (_SHARD_RE.match(shard.name) and shard.is_dir() and not shard.is_symlink()):
                continue
            for path in shard.iterdir():
                if (_ENTRY_RE.match(path.name) or _TEMP_RE.match(path.name)) and path.is_file():
                    yield path

    def info(self) -> CacheInfo:
        entries = size = 0
        for path in self._files():
            entries += path.name.endswith(".json") and not path.name.startswith(".")
            with contextlib.suppress(OSError):
                size += path.stat().st_size
        return CacheInfo(self.folder, entries, size)

    def clear(self) -> CacheInfo:
        """Removes every entry (and the cache's temporary files); returns what was removed.
        Other files in the folder are left, and so is every folder holding one."""
        removed = self.info()
        for path in list(self._files()):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
        for shard in self.folder.iterdir() if self.folder.is_dir() else ():
            if _SHARD_RE.match(shard.name) and shard.is_dir() and not shard.is_symlink():
                with contextlib.suppress(OSError):
                    shard.rmdir()  # only if empty
        return removed


def _read_entry(key: str, text: str, npz_path: Path) -> dict:
    entry = json.loads(text)
    if entry.get("format") != FORMAT or entry.get("key") != key:
        raise ValueError("another format or key")
    payload = entry["payload"]
    if entry.get("checksum") != _checksum(payload) or payload["status"] != "ok":
        raise ValueError("checksum")
    if not isinstance(payload["metrics"], dict):
        raise ValueError("metrics")
    code = payload.get("code")
    if not (isinstance(code, dict) and code):  # an entry that cannot say what ran is not served
        raise ValueError("code")
    series = None
    if payload["series"] is not None:
        names, digest = payload["series"]["names"], payload["series"]["sha256"]
        data = npz_path.read_bytes()
        if hashlib.sha256(data).hexdigest() != digest:
            raise ValueError("series checksum")
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            if len(npz.files) != len(names):
                raise ValueError("series columns")
            arrays = [npz[f"arr_{i}"] for i in range(len(names))]
        if len({a.shape for a in arrays}) != 1:
            raise ValueError("series shape")
        if any(a.dtype != np.float64 or a.ndim != 1 for a in arrays):
            raise ValueError("series dtype")
        series = dict(zip(names, arrays))
    return {
        "metrics": payload["metrics"],
        "series": series,
        "status": "ok",
        "error": "",
        "traceback": "",
        "wall_time_s": float(payload["wall_time_s"]),
        "pid": payload["pid"],
        "host": payload["host"],
        "cached": True,
        "code": code,
    }


def _checksum(payload: dict) -> str:
    return hashlib.sha256(_canonical_json(payload).encode("utf-8")).hexdigest()


def _canonical_json(data) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _write_atomic(path: Path, data: bytes) -> None:
    # No fsync: a killed process never leaves a torn file behind a rename; a torn one after
    # a power cut fails its checksum and is recomputed.
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


# --- keys ---------------------------------------------------------------------------------


def case_key(fn: Callable, params: Mapping) -> str:
    """The cache key of `fn(params)` under the code of this process (hex SHA-256).

    Raises TypeError for a parameter value that is not plain data (see `sweeps.space`).
    """
    import workbench

    material = {
        "format": FORMAT,
        "fn": f"{fn.__module__}:{fn.__qualname__}",
        "params": _canonical(dict(params)),
        "workbench": workbench.__version__,
        "data": data_digest(),
        "module": _outside_module_digest(fn.__module__),
        "runtime": _runtime(),
    }
    return hashlib.sha256(_canonical_json(material).encode("utf-8")).hexdigest()


def _canonical(value):
    """Plain JSON for a parameter value; types JSON would merge (a tuple and a list, an
    np.float32 and a float) are tagged apart."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        return {"__numpy__": value.dtype.str, "value": value.item()}
    if type(value) in (int, float):
        return value
    if isinstance(value, (int, float)):  # an IntEnum, say: its own type may act otherwise
        kind = f"{type(value).__module__}.{type(value).__qualname__}"
        return {"__type__": kind, "value": float(value) if isinstance(value, float) else int(value)}
    if isinstance(value, np.ndarray):
        return {
            "__ndarray__": value.dtype.str,
            "shape": list(value.shape),
            "data": value.ravel().tolist(),
        }
    if isinstance(value, tuple):
        return {"__tuple__": [_canonical(v) for v in value]}
    if isinstance(value, list):
        return [_canonical(v) for v in value]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        return {"__dict__": {k: _canonical(v) for k, v in value.items()}}
    raise TypeError(f"parameter value {value!r} is not plain data; it has no cache key")


@functools.cache
def _digest_roots() -> tuple[tuple[str, Path], ...]:
    """(package name, folder) of the installed package and of its three mapped folders (in a
    checkout diagrams/, studies/ and sdf/; in a wheel inside the package, read once)."""
    import workbench

    package = Path(workbench.__file__).resolve().parent
    roots = [("workbench", package)]
    for name in _SUBPACKAGES:
        spec = importlib.util.find_spec(name)  # finds the folder without importing it
        for location in (spec.submodule_search_locations or []) if spec else []:
            folder = Path(location).resolve()
            if not folder.is_relative_to(package):
                roots.append((name, folder))
    return tuple(roots)


@functools.cache
def _source_digest(suffixes: tuple[str, ...] = DIGESTED_SUFFIXES) -> str:
    roots = _digest_roots()
    nested = {folder for _, folder in roots[1:]}
    h = hashlib.sha256()
    for name, folder in roots:
        files = []
        for dirpath, dirnames, filenames in os.walk(folder):
            here = Path(dirpath)
            dirnames[:] = sorted(
                d
                for d in dirnames
                if d != "__pycache__" and not d.startswith(".") and here / d not in nested
            )
            files += [here / f for f in filenames if f.endswith(suffixes)]
        for path in sorted(files):
            relative = path.relative_to(folder).as_posix()
            h.update(f"{name}/{relative}\0".encode())
            h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def code_digest() -> str:
    """SHA-256 over every .py, .yaml, .sdf, .xml (.vtk, .obj) file of the installed
    `workbench` package and its `diagrams`, `studies` and `models` folders, by path and
    content; computed once per process."""
    return _source_digest()


def data_digest() -> str:
    """SHA-256 over the data files `code_digest` reads (all but the Python source)."""
    return _source_digest(tuple(s for s in DIGESTED_SUFFIXES if s != ".py"))


def loaded_code() -> dict[str, str]:
    """Every workbench source file loaded in this process, "package/relative path" →
    SHA-256: what a case computed here may have run."""
    code = {}
    for module in list(sys.modules.values()):
        found = _source_name(getattr(module, "__file__", None))
        if found is not None:
            name, path = found
            code[name] = _file_digest(path)
    return dict(sorted(code.items()))


@functools.lru_cache(maxsize=65536)
def _source_name(file: str | None) -> tuple[str, Path] | None:
    """("package/relative path", resolved path) of a module file inside the digested
    folders, else None; remembered, as a process holds a thousand modules."""
    if not file or not file.endswith(".py"):
        return None
    path = Path(file).resolve()
    for name, folder in reversed(_digest_roots()):  # mapped folders before the package
        if path.is_relative_to(folder):
            return f"{name}/{path.relative_to(folder).as_posix()}", path
    return None


def code_unchanged(code: dict[str, str]) -> bool:
    """Whether each recorded source file still exists here with the recorded content."""
    folders = dict(_digest_roots())
    for name, digest in code.items():
        package, _, relative = name.partition("/")
        folder = folders.get(package)
        if folder is None or not relative:
            return False
        try:
            if _file_digest((folder / relative).resolve()) != digest:
                return False
        except OSError:
            return False
    return True


_FILE_DIGESTS: dict[tuple[Path, int, int], str] = {}


def _file_digest(path: Path) -> str:
    """A file's SHA-256, read once per (path, mtime, size) in a process."""
    stat = path.stat()
    key = (path, stat.st_mtime_ns, stat.st_size)
    if key not in _FILE_DIGESTS:
        _FILE_DIGESTS[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return _FILE_DIGESTS[key]


@functools.cache
def _outside_module_digest(module: str) -> str | None:
    """The SHA-256 of the case function's module file when it is not part of the package
    `code_digest` reads (a user's own case function), else None."""
    file = getattr(sys.modules.get(module), "__file__", None)
    if not file:
        return None
    path = Path(file).resolve()
    if any(path.is_relative_to(folder) for _, folder in _digest_roots()):
        return None
    return hashlib.sha256(path.read_bytes()).hexdigest()


@functools.cache
def _runtime() -> dict:
    versions = {"python": platform.python_version()}
    for name in ("drake", "numpy", "scipy"):
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


# --- the process-wide setting -------------------------------------------------------------

_active: tuple[CaseCache | None, bool] = (None, False)


@contextlib.contextmanager
def use(cache: CaseCache | None, *, fresh: bool = False):
    """Within the block, `run_sweep` calls that are given no `cache` use `cache` (None: no
    cache); `fresh=True` makes them recompute every case and overwrite its entry. The
    `workbench study`, `reproduce` and `sweep` commands run under it, so a study's `run`
    needs no cache argument of its own."""
    global _active
    if cache is not None and not isinstance(cache, CaseCache):
        raise bad_value("cache", cache, "a CaseCache or None")
    before = _active
    _active = (cache, bool(fresh))
    try:
        yield cache
    finally:
        _active = before


def active() -> tuple[CaseCache | None, bool]:
    """(cache, fresh) as `use` set them for this process; (None, False) outside any `use`."""
    return _active


def resolve(cache, fresh: bool | None) -> tuple[CaseCache | None, bool]:
    """`run_sweep`'s (cache, fresh) arguments: DEFAULT takes the process setting, and so does
    fresh=None with it."""
    if cache is DEFAULT:
        cache, active_fresh = _active
        return cache, active_fresh if fresh is None else bool(fresh)
    if cache is not None and not isinstance(cache, CaseCache):
        raise bad_value("cache", cache, "a CaseCache, None (no cache) or DEFAULT")
    return cache, bool(fresh)


__all__ = [
    "DEFAULT",
    "CacheInfo",
    "CaseCache",
    "active",
    "case_key",
    "code_unchanged",
    "data_digest",
    "loaded_code",
    "code_digest",
    "resolve",
    "use",
]
