"""Guard against stale numba caches.

numba's ``cache=True`` keys a compiled function on *its own* source file only: after an edit of
``contact.py``, the cached ``dynamics.advance`` (which inlines the contact code) would still run
the old version. This guard hashes every kernel source of a package (every module that compiles
with numba, found by :func:`kernel_sources`, and the compile decorators of :mod:`track_sim._jit`)
and, when the hash differs from the one stored beside the cache files, removes that package's
cache files before any kernel is loaded, so they recompile once. Called from
``track_sim/__init__.py`` and ``track_fe/__init__.py``. (The sources were once a hand-kept list,
which missed ``terrain.py`` and ``slides.py``, whose helpers ``dynamics.advance`` inlines, and
``track_fe/artefacts.py``.)
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

_COMPILES = re.compile(rb"^\s*@(leaf|kernel|njit|jit|numba\.njit)\b|\bnjit\(", re.M)
_FROM_MODULE = re.compile(rb"^\s*from (track_\w+)\.(\w+) import", re.M)
_FROM_PACKAGE = re.compile(rb"^\s*from (track_\w+) import \(?([\w, \n]+)\)?", re.M)


def kernel_sources(pkg: Path) -> tuple[str, ...]:
    """The modules of ``pkg`` that compile functions with numba (sorted names)."""
    return tuple(sorted(f.name for f in Path(pkg).glob("*.py") if _COMPILES.search(f.read_bytes())))


def kernel_closure(pkg: Path, sources: tuple[str, ...]) -> list[Path]:
    """``sources`` of ``pkg`` and every track_* module they import, transitively (sorted paths):
    a compiled function freezes the module constants it reads (model.py's layouts, the contract's
    body numbers) and inlines the compiled functions it calls, wherever they live."""
    root = Path(pkg).resolve().parent
    todo = [Path(pkg).resolve() / name for name in sources]
    seen: set[Path] = set()
    while todo:
        f = todo.pop()
        if f in seen or not f.is_file():
            continue
        seen.add(f)
        text = f.read_bytes()
        for p, m in _FROM_MODULE.findall(text):
            todo.append(root / p.decode() / f"{m.decode()}.py")
        for p, names in _FROM_PACKAGE.findall(text):
            todo += [root / p.decode() / f"{n.strip()}.py" for n in names.decode().split(",") if n.strip()]
    return sorted(seen)


def _cache_dirs(pkg: Path) -> list[Path]:
    dirs = [pkg / "__pycache__"]
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        dirs.append(Path(env))
    return dirs


def guard(pkg: Path | None = None, sources: tuple[str, ...] | None = None) -> None:
    """Drop the numba caches of ``pkg`` (default track_sim) if any of ``sources`` (default
    :func:`kernel_sources`) changed."""
    here = Path(__file__).resolve().parent
    pkg = here if pkg is None else Path(pkg)
    sources = kernel_sources(pkg) if sources is None else sources
    h = hashlib.sha256((here / "_jit.py").read_bytes())
    for f in kernel_closure(pkg, sources):
        h.update(f.name.encode() + f.read_bytes())
    digest = h.hexdigest()[:16]
    stems = {n[:-3] for n in sources}
    for d in _cache_dirs(pkg):
        stamp = d / f"{pkg.name}_kernels.sha"
        try:
            if stamp.exists() and stamp.read_text().strip() == digest:
                continue
            if d.is_dir():
                for f in d.iterdir():
                    if f.suffix in (".nbi", ".nbc") and f.name.split(".")[0] in stems:
                        f.unlink(missing_ok=True)
                stamp.write_text(digest)
        except OSError:  # read-only install or a concurrent cleaner: numba then recompiles or reuses
            pass
