"""The numba cache guard (track_sim._kernel_cache): an edit of any module a compiled kernel
depends on, in its own package or another, drops that package's cached kernels; other edits do not."""

from __future__ import annotations

from pathlib import Path

import track_sim
from track_sim._kernel_cache import guard, kernel_closure, kernel_sources


def _package(root: Path) -> Path:
    pkg = root / "track_demo"
    pkg.mkdir()
    (pkg / "kern.py").write_text("from track_demo.consts import N\n\n@leaf\ndef f(x):\n    return x + N\n")
    (pkg / "consts.py").write_text("N = 3\n")
    (pkg / "other.py").write_text("def g():\n    return 1\n")
    (pkg / "__pycache__").mkdir()
    return pkg


def _cached(pkg: Path) -> None:
    for name in ("kern.f-4.py311.nbi", "kern.f-4.py311.0.nbc", "other.py311.pyc"):
        (pkg / "__pycache__" / name).write_text("x")


def _left(pkg: Path) -> set[str]:
    return {f.name for f in (pkg / "__pycache__").iterdir() if not f.name.endswith(".sha")}


def test_an_edit_of_an_imported_constant_module_drops_the_kernels_and_nothing_else_does(tmp_path):
    pkg = _package(tmp_path)
    assert kernel_sources(pkg) == ("kern.py",)
    assert [f.name for f in kernel_closure(pkg, ("kern.py",))] == ["consts.py", "kern.py"]
    _cached(pkg)
    guard(pkg)  # no stamp yet: cannot know what they were compiled from
    assert _left(pkg) == {"other.py311.pyc"}
    _cached(pkg)
    guard(pkg)
    assert "kern.f-4.py311.nbi" in _left(pkg)  # nothing changed: kept
    (pkg / "other.py").write_text("def g():\n    return 2\n")
    guard(pkg)
    assert "kern.f-4.py311.nbi" in _left(pkg)  # not a kernel dependency
    (pkg / "consts.py").write_text("N = 4\n")
    guard(pkg)
    assert _left(pkg) == {"other.py311.pyc"}


def test_the_shipped_kernels_depend_on_the_modules_they_inline():
    pkg = Path(track_sim.__file__).resolve().parent
    names = {f"{f.parent.name}/{f.name}" for f in kernel_closure(pkg, kernel_sources(pkg))}
    # terrain.depth and slides are inlined into dynamics.advance; model.py's layout constants are frozen
    assert {"track_sim/terrain.py", "track_sim/slides.py", "track_sim/model.py", "track_sim/contact.py"} <= names
    fe = pkg.parent / "track_fe"
    assert "track_core/contract.py" in {f"{f.parent.name}/{f.name}" for f in kernel_closure(fe, kernel_sources(fe))}
