"""Writing study outputs: whole or not at all, with the run's provenance.

A study writes into a temporary sibling folder and moves it into place only when everything
is written (`atomic_directory`), so a failed study never leaves a report that looks whole.
"""

from __future__ import annotations

import contextlib
import csv
import importlib.metadata
import json
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from workbench.errors import StudyIncomplete


@contextlib.contextmanager
def atomic_directory(final: Path):
    """Yields a fresh temporary folder; on success it replaces `final`, on error it vanishes.

    A `StudyIncomplete` error (some cases failed) is not a loss: the folder, with the
    finished cases and the error's summary as summary.json, replaces `final` before the error
    goes on. An interrupt (Ctrl+C, SIGTERM) leaves `final` as it was. Temporary folders of a
    process that was killed outright are removed by the next run into the same place.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(final)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.{os.getpid()}.", dir=final.parent))
    os.chmod(tmp, 0o755)  # mkdtemp makes it owner-only; a report is for everyone to read
    try:
        yield tmp
    except StudyIncomplete as e:
        write_json(tmp / "summary.json", {**e.summary, "provenance": provenance()})
        _replace(tmp, final)
        raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _replace(tmp, final)


def _replace(tmp: Path, final: Path) -> None:
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.{os.getpid()}.old")
        os.replace(final, old)
    os.replace(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def remove_stale(final: Path) -> None:
    """Removes `.<name>.<pid>.*` siblings of `final` whose process no longer runs."""
    for path in final.parent.glob(f".{final.name}.*"):
        pid = path.name[len(final.name) + 2 :].split(".", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def write_csv(path: Path, columns: dict[str, np.ndarray], *, fmt: str = "%.9g") -> None:
    """Writes equal-length columns with a header row (deterministic formatting)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        for row in data:
            writer.writerow([fmt % v for v in row])


def write_json(path: Path, data) -> None:
    with open(path, "w") as f:
        json.dump(_plain(data), f, indent=2, sort_keys=False, allow_nan=True)
        f.write("\n")


def provenance() -> dict:
    """Versions and the git commit of the code that produced a result."""
    from workbench import __version__

    info = {
        "workbench": __version__,
        "python": platform.python_version(),
        "drake": _package_version("drake"),
        "numpy": np.__version__,
        "platform": platform.platform(),
    }
    try:
        import scipy

        info["scipy"] = scipy.__version__
    except ImportError:  # pragma: no cover
        pass
    info["git_commit"] = _git_commit()
    return info


def _package_version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _git_commit() -> str | None:
    """HEAD of the checkout holding this package, or else of the working directory (a
    non-editable install runs from site-packages, outside any checkout)."""
    for where in (Path(__file__).resolve().parent, Path.cwd()):
        try:
            out = subprocess.run(
                ["git", "rev-parse", "HEAD"],
                cwd=where,
                capture_output=True,
                text=True,
                timeout=5,
            )
        except (OSError, subprocess.TimeoutExpired):
            continue
        if out.returncode == 0 and out.stdout.strip():
            return out.stdout.strip()
    return None


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x
