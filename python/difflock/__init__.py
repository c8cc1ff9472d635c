"""difflock from Python: the C++ simulator, sweeps and model analysis in-process.

    import difflock
    r = difflock.simulate("split-mu", "smc")             # one closed-loop run
    r.trace["omega_1"], r.metrics["t_sync_s"], r.config  # trace.csv, metrics.json, config.toml
    rows = difflock.sweep("gravel", "lqr")               # runs.csv as a list of dicts
    m = difflock.analyze_model("6x4", locks="ia")        # analyze model --format json

Everything is what the CLI command of the same name computes, through the same C++ code, so
the numbers are identical bit for bit. The GIL is released while C++ runs; a sweep runs in
the C++ thread pool. Bad input raises difflock.InputError (a ValueError) with the CLI's
message and the attributes file, line, key and problem.

A controller written in Python runs in the loop of the C++ plant, sensors and actuators:

    class Brake:
        def step(self, inp):                  # inp: difflock.EcuInput, every Ts
            return {"brake_request_Nm": [0, 0, 300.0, 0]}
    difflock.simulate("split-mu", controller=Brake())

step() returns a dict, a difflock.EcuOutput or any object with some of its fields as
attributes (engine_override, engine_request_Nm, brake_request_Nm[4], lock_request[3],
phase, abort_reason); fields left out keep their defaults (the driver's engine torque, no
braking, no lock request). An optional reset(inp) is called before the first tick. An
exception raised by step() ends the run and is raised again by simulate().

difflock.dask runs sweeps and the whole study on a Dask cluster; difflock.plot draws the
report's figures. The native module (difflock._core) is imported when first needed, so
difflock.plot works where it was not built.
"""

from __future__ import annotations

import csv
import io
import json
import numbers
import os

__all__ = [
    "InputError",
    "EcuInput",
    "EcuOutput",
    "Result",
    "simulate",
    "sweep",
    "study",
    "analyze_model",
    "phase_names",
]

_core_module = None


def _native():
    """The native module, or ImportError saying how to get it."""
    global _core_module
    if _core_module is None:
        try:
            from . import _core as core  # noqa: PLC0415 (deferred on purpose)
        except ImportError as e:  # not built (DIFFLOCK_BUILD_PYTHON=OFF) or another Python
            raise ImportError(
                "difflock's native module difflock._core is not available ("
                + str(e)
                + "); build it with `bash scripts/setup.sh` (CMake option "
                "DIFFLOCK_BUILD_PYTHON, needs python3-dev and pybind11-dev) for this "
                "interpreter"
            ) from e
        _core_module = core
    return _core_module


def __getattr__(name):
    # InputError, EcuInput and EcuOutput live in the native module.
    if name in ("InputError", "EcuInput", "EcuOutput"):
        return getattr(_native(), name)
    raise AttributeError(f"module 'difflock' has no attribute {name!r}")


def _sets(overrides):
    """overrides {"table.key": value} -> ["table.key=value"] as `--set` takes them.

    A str is passed as written, exactly as after `--set KEY=` (e.g. "allocated", "1e4");
    bool -> true/false; int/float -> Python's shortest round-trip repr (so the double is
    the one given).
    """
    if overrides is None:
        return []
    if isinstance(overrides, (list, tuple)):
        return [str(s) for s in overrides]  # already KEY=VALUE strings
    out = []
    for key, value in overrides.items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, numbers.Integral):
            text = str(int(value))
        elif isinstance(value, numbers.Real):
            text = repr(float(value))
        else:
            text = str(value)
        out.append(f"{key}={text}")
    return out


def _numpy():
    import numpy  # noqa: PLC0415

    return numpy


class Result:
    """One closed-loop run: what `difflock simulate` writes, in memory.

    trace   -- {trace.csv column: 1-D numpy array}; numbers float64 (flags 0.0/1.0), the
               phase column a str array
    metrics -- the metrics.json content (dict), "timing" included (wall clock, not
               reproducible)
    config  -- the config.toml text (the fully resolved configuration)
    """

    def __init__(self, trace, metrics, config):
        self.trace = trace
        self.metrics = metrics
        self.config = config

    @property
    def columns(self):
        return list(self.trace)

    def to_pandas(self):
        """The trace as a pandas DataFrame (columns in trace.csv order)."""
        try:
            import pandas  # noqa: PLC0415
        except ImportError as e:
            raise ImportError("Result.to_pandas() needs pandas (Debian: python3-pandas)") from e
        return pandas.DataFrame(self.trace, columns=list(self.trace))

    def __repr__(self):
        rows = len(next(iter(self.trace.values()))) if self.trace else 0
        sync = self.metrics.get("synchronized")
        return f"<difflock.Result {rows} rows, synchronized={sync}>"


def simulate(scenario="split-mu", controller="smc", engine_mode=None, overrides=None):
    """One closed-loop run, as `difflock simulate`.

    scenario    -- built-in name ("split-mu", "gravel") or a scenario TOML path
    controller  -- "none", "lqr", "mpc", "smc", None (the scenario's sim.controller) or an
                   object with step(inp) (a Python controller, see the module's doc)
    engine_mode -- "zero", "driver-hold", "free", "limit-only" or None (built-in controllers)
    overrides   -- {"table.key": value} applied last, exactly like --set
    """
    core = _native()
    np = _numpy()
    obj = None
    name = ""
    if controller is None:
        name = ""
    elif isinstance(controller, str):
        name = controller
    else:
        obj = controller
    names, kinds, columns, metrics, config = core.simulate(
        os.fspath(scenario), name, engine_mode or "", _sets(overrides), obj
    )
    phases = np.array(core.phase_names())
    trace = {}
    for n, k, col in zip(names, kinds, columns):
        trace[n] = phases[col.astype(np.int64)] if k == "phase" else col
    return Result(trace, json.loads(metrics), config)


def _rows(runs_csv_text):
    """runs.csv text -> list of dicts: numbers float (run int), true/false bool, empty None."""
    from .plot._common import parse_cell  # the report's cell rule; no matplotlib at import

    reader = csv.DictReader(io.StringIO(runs_csv_text))
    rows = []
    for r in reader:
        row = {k: parse_cell(v) for k, v in r.items()}
        if isinstance(row.get("run"), float):
            row["run"] = int(row["run"])
        rows.append(row)
    return rows


def sweep(scenario, controller, grid="thesis", jobs=None, overrides=None):
    """One controller over a tuning grid, as `difflock sweep`: the rows of runs.csv.

    grid -- "thesis" (Table 4.2/4.3 grid of the controller), a built-in grid name or a grid
            TOML path; jobs -- C++ threads (None: all cores); overrides -- as simulate's
            (win over the grid's [fixed]; refused for a swept key)
    """
    core = _native()
    specs = core.plan_sweep(os.fspath(scenario), controller, os.fspath(grid), _sets(overrides))
    results = core.run_specs(specs, jobs or 0, True)
    return _rows(core.runs_csv(specs, [m for m, _ in results]))


def study(out_dir, jobs=None, force=False):
    """The whole thesis study with the robustness campaign and the authority map, as
    `difflock study --no-report`, in this process's C++ thread pool; returns the directory
    written. difflock.dask.study runs it on a cluster."""
    core = _native()
    threads = core.resolve_jobs(jobs or 0)
    return _run_study(core, out_dir, force, threads,
                      lambda specs: core.run_specs(specs, threads, True))


def _run_study(core, out_dir, force, jobs, run):
    """Drives a StudyJob (study/whole_study.hpp) stage by stage, each stage's runs through
    `run(specs) -> [(metrics_json, files), ...]`: the authority map (stage 2) is planned
    from the campaign's results (stage 1), as in `difflock study`."""
    import time  # noqa: PLC0415

    job = core.StudyJob(os.fspath(out_dir), force)
    while not job.done():
        specs = job.specs()
        t0 = time.perf_counter()
        results = run(specs)
        job.submit(results, time.perf_counter() - t0)
    return job.finish(json.dumps({"difflock_version": core.version, "jobs": jobs}))


_MATRICES = ("B", "G", "T", "B_tilde", "G_tilde", "T_inv", "G_tilde_forces")


def analyze_model(layout="6x4", locks=None, overrides=None):
    """`difflock analyze model --format json` as a dict, the matrices as numpy arrays.

    layout -- "4x2", "6x4", "6x6", "8x8" or a layout TOML path; locks -- "ia,iw_rear",
    "none", "all", a list of names, or None (none); overrides -- {"model.KEY": value}
    """
    core = _native()
    np = _numpy()
    if locks is None:
        locks = "none"
    elif not isinstance(locks, str):
        locks = ",".join(locks) if locks else "none"
    doc = json.loads(core.analyze_model(os.fspath(layout), locks, _sets(overrides)))
    for k in _MATRICES:
        if k in doc:
            doc[k] = np.array(doc[k], dtype=np.float64)
    return doc


def phase_names():
    """Supervisor phase names, as in trace.csv's phase column."""
    return list(_native().phase_names())
