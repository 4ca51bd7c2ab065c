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


@contextlib.contextmanager
def atomic_directory(final: Path):
    """Yields a fresh temporary folder; on success it replaces `final`, on error it vanishes."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    os.chmod(tmp, 0o755)  # mkdtemp makes it owner-only; a report is for everyone to read
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old.{os.getpid()}")
        os.replace(final, old)
    os.replace(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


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
