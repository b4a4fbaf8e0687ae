"""Shared paths and helpers of the Python binding tests.

Run by CTest (test `python_bindings`) with PYTHONPATH set to the built module's
folder and GRASPABILITY_CLI to the CLI of the same build; by hand:

    PYTHONPATH=build/python GRASPABILITY_CLI=build/graspability \
        /usr/bin/python3 -m pytest tests/python
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
# Sensor data lives next to the repository, never inside it (../shared/data).
DATA = REPO / ".." / "shared" / "data"
BOX_PCD = REPO / "clouds" / "box.pcd"
PHOXI_DEPTH = DATA / "gqcnn" / "examples" / "clutter" / "phoxi" / "dex-net_4.0" / "depth_0.npy"
PHOXI_MASK = DATA / "gqcnn" / "examples" / "clutter" / "phoxi" / "dex-net_4.0" / "segmask_0.png"
PHOXI_INTR = DATA / "gqcnn" / "calib" / "phoxi.intr"


def need(path):
    """Skips the test when a data file is missing (e.g. a checkout without ../shared)."""
    if not path.exists():
        pytest.skip(f"{path} not found")
    return path


def cli_path():
    cli = os.environ.get("GRASPABILITY_CLI") or str(REPO / "build" / "graspability")
    if not Path(cli).exists():
        pytest.skip("GRASPABILITY_CLI is not set to the graspability binary")
    return cli


def run_cli_json(*args):
    """`graspability detect ARGS --json -` run in the repository; the parsed JSON and its text."""
    out = subprocess.run([cli_path(), "--quiet", "detect", *map(str, args), "--json", "-"],
                         cwd=REPO, check=True, capture_output=True, text=True)
    return json.loads(out.stdout), out.stdout
