# SPDX-License-Identifier: MIT
"""Shared fixtures. Under ``mpiexec -n 2`` every rank runs the same tests."""

import gc
import json
import os
import tempfile
from pathlib import Path

import pytest
from mpi4py import MPI


def pytest_configure(config):
    """Let a test wait for a form another pytest worker compiles (DOLFINx's default: 10 s).

    ``make test`` runs the serial tests on every core (pytest-xdist); two workers that need
    the same form share one compilation through the JIT cache, and a large form takes longer
    than DOLFINx's default wait. The option file is found through ``XDG_CONFIG_HOME``, so the
    subprocesses that tests start see it too.
    """
    folder = Path(os.environ.get("FDCOUPLING_TEST_CONFIG") or tempfile.mkdtemp(prefix="fdc-cfg-"))
    (folder / "dolfinx").mkdir(parents=True, exist_ok=True)
    (folder / "dolfinx" / "dolfinx_jit_options.json").write_text(json.dumps({"timeout": 900}))
    os.environ["FDCOUPLING_TEST_CONFIG"] = os.environ["XDG_CONFIG_HOME"] = str(folder)


@pytest.fixture(autouse=True)
def _collect_and_sync():
    """Collect garbage and synchronise after each test: PETSc destructors can be collective."""
    yield
    gc.collect()
    MPI.COMM_WORLD.barrier()


@pytest.fixture
def shared_tmp(tmp_path_factory) -> Path:
    """A temporary folder that every rank sees (made on rank 0)."""
    comm = MPI.COMM_WORLD
    path = str(tmp_path_factory.mktemp("shared")) if comm.rank == 0 else None
    return Path(comm.bcast(path, root=0))


def run_cli(args: list[str], capsys) -> tuple[int, dict | None, str]:
    """Run ``fdcoupling ARGS``; return the exit code, the last-line JSON (rank 0) and stderr."""
    from fdcoupling.cli import main

    code = main(args)
    captured = capsys.readouterr()
    lines = captured.out.strip().splitlines()
    record = None
    if "--json" in args and MPI.COMM_WORLD.rank == 0:
        record = json.loads(lines[-1])
    return code, record, captured.err
