"""Fixtures for the end-to-end tests of the `worldgen` command line."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen")).resolve()


def run(*args, cwd=None, check=False):
    """Runs worldgen; returns the CompletedProcess (text output)."""
    proc = subprocess.run([str(WORLDGEN), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"worldgen {' '.join(map(str, args))} failed ({proc.returncode}):\n{proc.stderr}")
    return proc


@pytest.fixture(scope="session")
def default_build(tmp_path_factory):
    """The default scene built once for the session: (output folder, report path, process)."""
    out = tmp_path_factory.mktemp("default") / "out"
    report = out.parent / "report.json"
    proc = run("build", ROOT / "scenes" / "default.toml", "--out", out, "--report", report, check=True)
    return out, report, proc
