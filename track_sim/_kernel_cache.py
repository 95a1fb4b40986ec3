"""Guard against stale numba caches.

numba's ``cache=True`` keys a compiled function on *its own* source file only: after an edit of
``contact.py``, the cached ``dynamics.advance`` (which inlines the contact code) would still run
the old version. This guard hashes every kernel source of track_sim and, when the hash differs
from the one stored beside the cache files, removes track_sim's cache files before any kernel is
loaded, so they recompile once. Called from ``track_sim/__init__.py``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

KERNEL_SOURCES = ("banded.py", "contact.py", "drive.py", "dynamics.py", "joints.py", "model.py")


def _cache_dirs(pkg: Path) -> list[Path]:
    dirs = [pkg / "__pycache__"]
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        dirs.append(Path(env))
    return dirs


def guard() -> None:
    pkg = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in KERNEL_SOURCES:
        h.update((pkg / name).read_bytes())
    digest = h.hexdigest()[:16]
    for d in _cache_dirs(pkg):
        stamp = d / "track_sim_kernels.sha"
        try:
            if stamp.exists() and stamp.read_text().strip() == digest:
                continue
            if d.is_dir():
                for f in d.iterdir():
                    if f.suffix in (".nbi", ".nbc") and f.name.split(".")[0] in {n[:-3] for n in KERNEL_SOURCES}:
                        f.unlink(missing_ok=True)
                stamp.write_text(digest)
        except OSError:  # read-only install or a concurrent cleaner: numba then recompiles or reuses
            pass
