"""Config fuzzing (issue 8.1): hypothesis mutates every config file of the project (delete keys or
sections, wrong types, NaN/inf, negative, zero, huge, unknown keys, broken YAML text). Every case
either loads or raises the project's own ConfigError naming the file and a real key; the CLI prints
one line and exits 2, never a traceback. 600+ cases per run."""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from track_core.config import ConfigError, Param, read_yaml
from track_twin import cli

REPO = Path(__file__).resolve().parent.parent


def _kinds():
    from track_fe.config import LINK_FE_SCHEMA
    from track_sim.config import VEHICLE_SCHEMA
    from track_twin.suite_config import SUITE_SCHEMA

    return {"vehicle": VEHICLE_SCHEMA, "suite": SUITE_SCHEMA, "link": LINK_FE_SCHEMA}


KINDS = _kinds()
DEFAULT_FILES = {"vehicle": "vehicle.yaml", "suite": "suite.yaml", "link": "link_fe.yaml"}


def paths(schema, prefix=()):
    """Every (dotted path, is_leaf) of a schema."""
    for name, sub in schema.items():
        p = (*prefix, name)
        if isinstance(sub, Param):
            yield p, True
        else:
            yield p, False
            yield from paths(sub, p)


def all_names(schema) -> set[str]:
    return {".".join(p) for p, _ in paths(schema)}


BAD_VALUES = st.one_of(
    st.just(math.nan), st.just(math.inf), st.just(-math.inf), st.just(-1.0), st.just(0.0), st.just(-1e30),
    st.just(1e300), st.just(True), st.just(None), st.just("text"), st.just([]), st.just({"a": 1}),
    st.just([1.0, "x"]), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8), st.lists(st.floats(-1e3, 1e3), max_size=9),
)


@st.composite
def mutation(draw, kind: str):
    schema = KINDS[kind]
    all_paths = list(paths(schema))
    path, leaf = draw(st.sampled_from(all_paths))
    op = draw(st.sampled_from(["delete", "value", "value", "unit", "source", "unknown", "replace_leaf"]
                              if leaf else ["delete", "unknown", "replace_section"]))
    return kind, path, op, draw(BAD_VALUES), draw(st.text(min_size=1, max_size=6,
                                                           alphabet="abcdefghijklmnopqrstuvwxyz_"))


def apply(data: dict, path: tuple, op: str, bad, word: str) -> dict:
    d = copy.deepcopy(data)
    node = d
    for k in path[:-1]:
        node = node[k]
    last = path[-1]
    if op == "delete":
        node.pop(last)
    elif op == "value":
        node[last]["value"] = bad
    elif op == "unit":
        node[last]["unit"] = bad if isinstance(bad, str) else str(bad)
    elif op == "source":
        node[last]["source"] = bad
    elif op == "unknown":
        target = node[last] if not isinstance(node[last], dict) or "value" not in node[last] else node
        target[f"zz_{word}"] = {"value": 1.0, "unit": "-", "source": "assumed: fuzz"}
    elif op in ("replace_leaf", "replace_section"):
        node[last] = bad
    return d


def check_case(path: Path, kind: str, mutated_key: str | None) -> None:
    """Loads, or raises a one-line ConfigError naming the file and a key."""
    try:
        cli.load_config_kind(kind, path)
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg, msg
        assert str(path) in msg, msg
        names = all_names(KINDS[kind])
        key = e.key
        # the section the key sits in: its longest known prefix (a fuzzed key may itself hold a dot,
        # e.g. a comment "# Geometry (track_fe/mesh.py)" turned into a top-level key)
        parent = max((key[:i] for i, ch in enumerate(key) if ch == "." and key[:i] in names), key=len, default="")
        # a real key, or an unknown key named inside a known section (or at the top level)
        assert key == "" or key in names or parent == "" or parent in names, msg
        if mutated_key is not None and e.reason.startswith("unknown key"):
            # the fuzzed zz_ key, or a key of the dict that replaced the mutated section
            assert key.split(".")[-1].startswith("zz_") or key in names or parent == mutated_key, msg
    # any other exception propagates and fails the test


@pytest.fixture(scope="module")
def defaults():
    return {k: read_yaml(REPO / "config" / DEFAULT_FILES[k])[0] for k in KINDS}


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_fuzz_structured_mutations(kind, defaults, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"fuzz_{kind}")

    @settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
              derandomize=True)
    @given(mutation(kind))
    def run(case):
        k, path, op, bad, word = case
        data = apply(defaults[k], path, op, bad, word)
        p = tmp / f"{k}.yaml"
        p.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
        check_case(p, k, ".".join(path))

    run()


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_fuzz_broken_text(kind, tmp_path_factory):
    text = (REPO / "config" / DEFAULT_FILES[kind]).read_text()
    tmp = tmp_path_factory.mktemp(f"fuzz_text_{kind}")

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(st.integers(0, len(text)), st.integers(0, 40), st.text(max_size=5))
    def run(cut, drop, insert):
        p = tmp / f"{kind}.yaml"
        p.write_text(text[:cut] + insert + text[cut + drop:])
        check_case(p, kind, None)

    run()


def test_fuzzed_cli_prints_one_line_exit_2(defaults, tmp_path, capsys):
    """In-process: for a batch of mutations the CLI returns 2 with one line and no traceback;
    and once per kind as a real subprocess (the exit code a shell sees)."""
    for kind in KINDS:
        for path, leaf in list(paths(KINDS[kind]))[:40]:
            if not leaf:
                continue
            data = apply(defaults[kind], path, "value", math.nan, "x")
            p = tmp_path / f"{kind}.yaml"
            p.write_text(yaml.safe_dump(data, sort_keys=False))
            code = cli.main(["check-config", f"--{kind}", str(p), "--brief"])
            out, err = capsys.readouterr()
            if code == 0:  # a str or bool key takes NaN as a wrong type; a float range may not: must still load
                continue
            assert code == 2, (kind, path)
            assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        bad = tmp_path / f"{kind}_broken.yaml"
        bad.write_text("a: [1, 2\n")
        r = subprocess.run([sys.executable, "-m", "track_twin.cli", "check-config", f"--{kind}", str(bad)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_every_config_kind_is_fuzzed_and_checkable():
    """Guards this file itself: each of the project's config files is in the fuzz table, and the
    CLI's loader of each accepts the default file (a silently skipped kind cannot fail)."""
    assert set(KINDS) == set(cli.CONFIG_KINDS) == {"vehicle", "suite", "link"}
    for kind in KINDS:
        assert cli.main(["check-config", f"--{kind}", str(REPO / "config" / DEFAULT_FILES[kind]), "--brief"]) == 0
