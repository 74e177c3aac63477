# SPDX-License-Identifier: MIT
"""Mutated demo scenes (hypothesis): whatever a mutation breaks, ``fdcoupling check``
answers with exit 0 or 2 (1 is an error past the checks), a one-line message naming the
file for 2, no traceback, within a minute.

A mutation replaces a value somewhere in a demo scene (by a value of another type, a
non-finite, huge, tiny, negative or zero number, a hostile string, a list of the wrong
length), scales a number by orders of magnitude, deletes a key or adds an unknown one; up
to three at once. The examples are derandomised, so CI runs the same ones every time;
``FDCOUPLING_FUZZ_EXAMPLES=N`` runs N random ones (a search before a release).
"""

import contextlib
import copy
import os
import signal
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpi4py import MPI

from fdcoupling.cli import main

SCENES = sorted((Path(__file__).parents[2] / "demos" / "scenes").glob("*.toml"))
DOCS = {p.stem: tomllib.loads(p.read_text()) for p in SCENES}
#: a check that takes longer than this is taken for a hang
TIMEOUT_S = 60
SEARCH = int(os.environ.get("FDCOUPLING_FUZZ_EXAMPLES", "0"))
LIMITS = {"cells": 1e5, "particles": 2e4}

NUMBERS = st.sampled_from([float("nan"), float("inf"), -float("inf"), 0.0, -1.0, 1e300,
                           1e-300, -1e-12, 0, -1, 2**62, 10**9])
STRINGS = st.sampled_from(["", " ", "..", "../../x", "/", "/dev/null", "nan", "\x00", "é" * 3,
                           "default", "box", "P1/P1", "unresolved", "x" * 300])
OTHER_TYPES = st.sampled_from([True, "1.0", [], [0.0], [1.0, 2.0, 3.0, 4.0], [[0.0, 0.0]],
                               ["x"], {}, {"a": 1}])
FACTORS = st.sampled_from([1e-6, 1e-3, 0.1, -1.0, 0.0, 10.0, 1e3, 1e6])
#: how often each mutation is drawn: mostly ones that keep the type, which reach the checks
#: behind the schema's (geometry, resolution, sizes, time steps)
ACTIONS = ["scale"] * 5 + ["same type"] * 3 + ["other type", "delete", "unknown"]


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _same_type(draw, value):
    """A value of the same kind as ``value``: a bad number, string or list entry."""
    if _is_number(value):
        return draw(NUMBERS)
    if isinstance(value, str):
        return draw(STRINGS)
    if isinstance(value, list) and value:
        out = list(value)
        i = draw(st.integers(0, len(out) - 1))
        change = draw(st.sampled_from(["entry", "drop", "append"]))
        if change == "drop":
            out.pop(i)
        elif change == "append":
            out.append(copy.deepcopy(out[i]))
        elif _is_number(out[i]):
            out[i] = draw(NUMBERS)
        elif isinstance(out[i], list) and out[i]:
            out[i] = [draw(NUMBERS), *out[i][1:]]
        else:
            out[i] = draw(STRINGS)
        return out
    return copy.deepcopy(draw(OTHER_TYPES))  # a fresh object: no cycles, no sharing


def _leaves(node, path=()):
    """Every (path, value) of the document's scalars and lists of scalars."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, (*path, key))
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for i, value in enumerate(node):
            yield from _leaves(value, (*path, i))
    else:
        yield path, node


def _parent(doc, path):
    for key in path[:-1]:
        doc = doc[key]
    return doc


@st.composite
def mutated_scenes(draw):
    name = draw(st.sampled_from(sorted(DOCS)))
    doc = copy.deepcopy(DOCS[name])
    for _ in range(draw(st.integers(1, 3))):
        leaves = list(_leaves(doc))
        if not leaves:
            break
        path, value = draw(st.sampled_from(leaves))
        if not path:
            break
        parent, key = _parent(doc, path), path[-1]
        action = draw(st.sampled_from(ACTIONS))
        if action == "scale" and _is_number(value):
            factor = draw(FACTORS)
            parent[key] = value * factor if isinstance(value, float) else int(value * factor)
        elif action == "delete" and isinstance(parent, dict):
            del parent[key]
        elif action == "unknown" and isinstance(parent, dict):
            parent[f"{key}_typo"] = copy.deepcopy(value)
        elif action == "other type":
            parent[key] = copy.deepcopy(draw(OTHER_TYPES))
        else:
            parent[key] = _same_type(draw, value)
    return name, doc


@contextlib.contextmanager
def _deadline(seconds: int):
    def hang(signum, frame):
        raise TimeoutError(f"check took more than {seconds} s")

    before = signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, before)


@pytest.mark.slow
@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="one process: the alarm is per process")
@settings(max_examples=SEARCH or 80, deadline=None, derandomize=not SEARCH, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(scene=mutated_scenes())
def test_a_mutated_demo_scene_is_checked_or_refused_cleanly(scene, tmp_path, capsys):
    name, doc = scene
    # meshes and packings a mutation makes large are refused by these limits, not built
    # (they are legitimate, only slow: a 10x wider tube meshes 0.7 M cells in minutes)
    doc["limits"] = LIMITS
    try:
        text = tomli_w.dumps(doc)
    except (TypeError, ValueError):  # not representable in TOML: the parser's business
        return
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    (tmp_path / "out").mkdir(exist_ok=True)
    with _deadline(TIMEOUT_S):
        code = main(["check", str(path), "--out", str(tmp_path / "out" / name)])
    err = capsys.readouterr().err
    # check runs no simulation: 1 would be an error past the checks ("internal error")
    assert code in (0, 2), (code, err, text)
    assert "Traceback" not in err, text
    if code == 2:
        assert err.startswith("fdcoupling: error: ") and path.name in err, err
