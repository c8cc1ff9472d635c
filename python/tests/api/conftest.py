"""Fixtures of the difflock Python API tests (run by CTest as python_api, label python).

CTest sets PYTHONPATH to build/python (the importable package of the build tree) and
DIFFLOCK_EXE to the CLI; run by hand:
    PYTHONPATH=build/python DIFFLOCK_EXE=build/difflock /usr/bin/python3 -m pytest python/tests/api
"""

import csv
import io
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]

# A 2 x 2 slice of the SMC grid (Table 4.3's axes and [fixed]): four runs keep the sweep
# tests fast while exercising axes, [fixed] and a --set on top.
SMALL_GRID = """controller = "smc"
[[axis]]
key = "smc.k1"
min = 5
max = 50
n = 2
spacing = "linear"
[[axis]]
key = "smc.k2"
min = 5
max = 50
n = 2
spacing = "linear"
[fixed]
"smc.q1" = 1
"smc.q2" = 1e3
"smc.q3" = 1
"smc.phi_radps" = 2.5
"""


@pytest.fixture(scope="session")
def exe():
    path = os.environ.get("DIFFLOCK_EXE", str(REPO / "build" / "difflock"))
    if not Path(path).is_file():
        pytest.fail(f"difflock CLI not found at {path} (set DIFFLOCK_EXE)")
    return path


@pytest.fixture(scope="session")
def small_grid(tmp_path_factory):
    p = tmp_path_factory.mktemp("grid") / "small_smc.toml"
    p.write_text(SMALL_GRID)
    return p


def run_cli(exe, *args, check=True):
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=check)


def read_trace_csv(path):
    """trace.csv -> {column: list of field texts}."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[i] for r in body] for i, name in enumerate(header)}


def same_bits(a, b):
    """Element-wise identical doubles (NaN compared as NaN: trace.csv writes every NaN as
    'nan', which drops the sign and payload)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return False
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    return bool(np.array_equal(nan_a, nan_b)) and bool(
        np.array_equal(a[~nan_a].view(np.uint64), b[~nan_b].view(np.uint64))
    )


def without_timing(metrics):
    return {k: v for k, v in metrics.items() if k != "timing"}


def load_json(path):
    with open(path) as f:
        return json.load(f)


def parse_runs_csv(text):
    import difflock

    return difflock._rows(text)


__all__ = ["run_cli", "read_trace_csv", "same_bits", "without_timing", "load_json", "io"]
