"""trace.mat through another tool: `difflock simulate --trace-format mat` read by
scipy.io.loadmat and compared with trace.csv and metrics.json of the same scenario.

Run: DIFFLOCK_EXE=build/difflock /usr/bin/python3 -m pytest python/tests/test_trace_mat.py
(CTest runs it as trace_mat_scipy with DIFFLOCK_EXE set). Without DIFFLOCK_EXE the
executable is looked for in build/ of the repository; the tests skip when there is none.

Tolerances: none. Every double of trace.mat must equal the trace.csv cell bit for bit
(trace.csv prints the shortest text that reads back to the same double), flags are the
0/1 of trace.csv, the phase cells the phase names, and the metrics struct equals
metrics.json exactly (JSON numbers are printed round-trip exact too).
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import subprocess
import tempfile
import unittest
from pathlib import Path

import numpy as np

try:
    import scipy.io
except ImportError:  # pragma: no cover - Debian's python3-scipy is installed by setup.sh
    scipy = None

REPO = Path(__file__).resolve().parents[2]
MATLAB_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}\Z")


def executable() -> Path | None:
    env = os.environ.get("DIFFLOCK_EXE")
    if env:
        return Path(env)
    p = REPO / "build" / "difflock"
    return p if p.is_file() else None


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(executable()), *args], capture_output=True, text=True, timeout=120)


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def cell_text(x) -> str:
    """A char cell as loadmat gives it (squeeze_me: a str, or an empty array for '')."""
    return x if isinstance(x, str) else "".join(np.asarray(x).ravel().tolist())


def assert_json_equal(tc: unittest.TestCase, mat, js, where: str):
    """metrics.json value `js` against its trace.mat counterpart (trace_mat.hpp's rule)."""
    if isinstance(js, dict):
        tc.assertIsInstance(mat, scipy.io.matlab.mat_struct, where)
        tc.assertEqual(list(mat._fieldnames), list(js.keys()), where)  # all valid names already
        for k, v in js.items():
            assert_json_equal(tc, getattr(mat, k), v, f"{where}.{k}")
    elif js is None:
        a = np.asarray(mat)
        tc.assertEqual(a.size, 0, where)  # []
        tc.assertEqual(a.dtype, np.float64, where)
    elif isinstance(js, bool):
        # A logical: scipy reads it as uint8 (a Python int once squeezed), never a double.
        tc.assertIsInstance(mat, (int, np.integer, np.bool_), where)
        tc.assertEqual(int(mat), int(js), where)
    elif isinstance(js, (int, float)):
        tc.assertIsInstance(mat, float, where)  # a double (squeezed to a Python float)
        tc.assertEqual(mat, float(js), where)
    elif isinstance(js, str):
        tc.assertEqual(cell_text(mat), js, where)
    else:
        tc.fail(f"{where}: unexpected JSON value {js!r} in metrics.json")


@unittest.skipIf(scipy is None, "scipy is not installed")
@unittest.skipIf(executable() is None, "no difflock executable (set DIFFLOCK_EXE or build it)")
class TraceMatTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="difflock_trace_mat_")
        root = Path(cls.tmp.name)
        cls.csv_dir, cls.mat_dir = root / "csv", root / "mat"
        common = ["simulate", "--scenario", "split-mu", "--controller", "smc"]
        for d, fmt in ((cls.csv_dir, []), (cls.mat_dir, ["--trace-format", "mat"])):
            r = run(*common, *fmt, "--out", str(d))
            assert r.returncode == 0, r.stderr
        cls.mat = scipy.io.loadmat(cls.mat_dir / "trace.mat", squeeze_me=True,
                                   struct_as_record=False)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_files_of_the_mat_run(self):
        names = sorted(p.name for p in self.mat_dir.iterdir())
        self.assertEqual(names, [".difflock-output.json", "config.toml", "metrics.json", "trace.mat"])

    def test_every_column_equals_trace_csv(self):
        header, rows = read_csv(self.csv_dir / "trace.csv")
        self.assertGreater(len(rows), 100)
        mapping = self.mat["trace_columns"]
        self.assertEqual(mapping.shape, (len(header), 2))
        self.assertEqual([cell_text(x) for x in mapping[:, 0]], header)
        var_names = [cell_text(x) for x in mapping[:, 1]]
        self.assertEqual(len(set(var_names)), len(var_names))
        for name in var_names:
            self.assertRegex(name, MATLAB_NAME)
            self.assertNotIn(name, ("metrics", "trace_columns"))
        for k, (col, var) in enumerate(zip(header, var_names)):
            csv_cells = [r[k] for r in rows]
            got = self.mat[var]
            self.assertEqual(len(got), len(rows), col)
            if col == "phase":
                self.assertEqual([cell_text(x) for x in got], csv_cells, col)
                continue
            self.assertEqual(got.dtype, np.float64, col)
            want = np.array([float(c) for c in csv_cells])
            nan = np.isnan(want)
            np.testing.assert_array_equal(np.isnan(got), nan, err_msg=col)
            # Exact: the same doubles, not merely close ones.
            self.assertTrue(np.array_equal(got[~nan], want[~nan]), col)

    def test_metrics_struct_equals_metrics_json(self):
        js = json.loads((self.mat_dir / "metrics.json").read_text())
        assert_json_equal(self, self.mat["metrics"], js, "metrics")
        # The run is the same one as the CSV run's, wall-clock timing apart.
        other = json.loads((self.csv_dir / "metrics.json").read_text())
        js.pop("timing")
        other.pop("timing")
        self.assertEqual(js, other)

    def test_plot_reads_trace_mat_like_trace_csv(self):
        # difflock.plot.trace on the MAT run directory plots the same data as on the CSV one
        # (drawn, not saved: the comparison is of the plotted arrays).
        import sys
        sys.path.insert(0, str(REPO / "python"))
        import matplotlib
        matplotlib.use("Agg")
        import difflock.plot
        cols = difflock.plot.load_trace_mat(self.mat_dir / "trace.mat")
        header, _ = read_csv(self.csv_dir / "trace.csv")
        self.assertEqual(list(cols), header)
        self.assertEqual(cols["phase"].dtype.kind, "U")
        a = difflock.plot.trace(self.csv_dir)
        b = difflock.plot.trace(self.mat_dir)
        self.assertEqual(a._suptitle.get_text(), b._suptitle.get_text())
        self.assertIn("SMC", a._suptitle.get_text())
        for x, y in zip(a.axes, b.axes, strict=True):
            for lx, ly in zip(x.lines, y.lines, strict=True):
                np.testing.assert_array_equal(np.asarray(lx.get_xdata(), float),
                                              np.asarray(ly.get_xdata(), float))
                np.testing.assert_array_equal(np.asarray(lx.get_ydata(), float),
                                              np.asarray(ly.get_ydata(), float))
        difflock.plot._common.plt().close("all")

    def test_bad_trace_format_is_one_line_exit_2_and_no_output(self):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "o"
            for extra in (["--trace-format", "xls"], ["--trace-format", "mat", "--no-trace"]):
                r = run("simulate", *extra, "--out", str(out))
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn("--trace-format", r.stderr)
                self.assertFalse(out.exists())
                self.assertEqual(os.listdir(d), [])

    def test_sweep_traces_as_mat(self):
        with tempfile.TemporaryDirectory() as d:
            grid = Path(d) / "grid.toml"
            grid.write_text('controller = "smc"\n[[axis]]\nkey = "smc.k1"\nvalues = [10, 40]\n')
            out = Path(d) / "sweep"
            r = run("sweep", "--scenario", "split-mu", "--controller", "smc", "--grid", str(grid),
                    "--traces", "--trace-format", "mat", "--out", str(out))
            self.assertEqual(r.returncode, 0, r.stderr)
            for i in ("000", "001"):
                run_dir = out / "traces" / i
                self.assertEqual(sorted(p.name for p in run_dir.iterdir()),
                                 ["config.toml", "metrics.json", "trace.mat"])
                m = scipy.io.loadmat(run_dir / "trace.mat", squeeze_me=True, struct_as_record=False)
                assert_json_equal(self, m["metrics"],
                                  json.loads((run_dir / "metrics.json").read_text()), "metrics")
                self.assertTrue(math.isfinite(float(m["t"][-1])))
            r = run("sweep", "--scenario", "split-mu", "--controller", "smc", "--grid", str(grid),
                    "--trace-format", "mat", "--out", str(Path(d) / "no"))
            self.assertEqual(r.returncode, 2, r.stderr)  # --trace-format needs --traces
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertFalse((Path(d) / "no").exists())


if __name__ == "__main__":
    unittest.main()
