"""Figs. 5.2-5.4: one closed-loop run over time (the "traces" family).

difflock.plot.trace(result) draws it for any run; the study report draws the representative
tuning of each controller on both roads (fig5_2_lqr_split_mu ... rep_smc_gravel).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from . import _common as C


def _representative(study: Path, road: str, controller: str):
    d = study / "representative" / road / controller
    return C.load_trace(d / "trace.csv"), C.load_json(d / "metrics.json"), C.load_toml(d / "config.toml")


def _col(trace: dict, *names: str):
    for n in names:
        if n in trace:
            return trace[n]
    return None


def _find_col(trace: dict, prefix: str, words: tuple[str, ...], exclude: tuple[str, ...] = ()):
    """First column starting with `prefix` whose name contains every word of `words` and
    none of `exclude` (trace column names of the estimator and references are chosen by
    the simulator's adapter; this keeps the report independent of the exact spelling)."""
    for name in trace:
        if name.startswith(prefix) and all(w in name for w in words) and not any(x in name for x in exclude):
            return trace[name]
    return None


def _events(metrics: dict) -> list[float]:
    ev = []
    if isinstance(metrics.get("t_start_s"), (int, float)):
        ev.append(float(metrics["t_start_s"]))
    lt = metrics.get("lock_times_s") or {}
    if isinstance(lt.get("ia"), (int, float)):
        ev.append(float(lt["ia"]))
    iw = [float(lt[k]) for k in ("iw_front", "iw_rear") if isinstance(lt.get(k), (int, float))]
    if iw:
        ev.append(max(iw))
    return ev


def _window(config: dict) -> tuple[tuple[float, float], bool]:
    clutch = config.get("clutch", {}) if isinstance(config.get("clutch"), dict) else {}
    lb = C.find_value(clutch, ["omega_lb", "omega_lb_radps", "window_lb_radps", "lb_radps"], ["lb"])
    ub = C.find_value(clutch, ["omega_ub", "omega_ub_radps", "window_ub_radps", "ub_radps"], ["ub"])
    if lb is None or ub is None:
        return C.DEFAULT_WINDOW, False
    return (lb, ub), True


def draw(trace, metrics: dict, config: dict, suptitle: str):
    """Figs. 5.2-5.4 for one run: (figure, notes). `trace` maps column names to sequences
    (lists or 1-D numpy arrays), `metrics` is metrics.json, `config` the parsed config.toml
    (may be empty: the engagement window and the rolling radius then fall back to the
    DESIGN.md defaults, said in the notes)."""
    t = trace.get("t")
    w = [trace.get(f"omega_{i}") for i in range(1, 5)]
    if t is None or any(c is None for c in w):
        raise C.MissingData("trace.csv lacks t or omega_1..omega_4")
    notes = []
    (lb, ub), from_config = _window(config)
    if not from_config:
        notes.append(f"engagement window not in config.toml; drawn at DESIGN.md defaults {lb}/{ub} rad/s")
    r = C.find_value(config.get("truck", {}) if isinstance(config.get("truck"), dict) else {},
                   ["r", "r_m", "radius_m", "rolling_radius_m", "wheel_radius_m"], ["radius"])
    if r is None:
        r = C.DEFAULT_RADIUS_M
        notes.append(f"rolling radius not in config.toml; 0 % slip line uses r = {r} m")
    avg = [(a + b + c + d) / 4 for a, b, c, d in zip(*w)]
    d_ia = [(a + b) / 2 - (c + d) / 2 for a, b, c, d in zip(*w)]
    d_f = [a - b for a, b in zip(w[0], w[1])]
    d_r = [c - d for c, d in zip(w[2], w[3])]
    plt = C.plt()
    fig, ax = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    ax = ax.ravel()
    ax[0].plot(t, avg, label=r"$\omega^{avg}_{1234}$", color="k")
    v = trace.get("v")
    if v is not None:
        ax[0].plot(t, [x / r for x in v], color="red", lw=1, label="0 % slip ($v/r$)")
    ref = _col(trace, "ref_omega_avg", "ref_avg", "ref_0")
    if ref is None:
        ref = _find_col(trace, "ref_", ("avg",), ("rate",))
    if ref is not None:
        # The ECU reports 0 where it controls nothing (before activation, after the locks).
        ref = [math.nan if x == 0.0 else x for x in ref]
        ax[0].plot(t, ref, color="grey", ls="--", lw=1, label="reference")
    ax[0].set_ylabel("rad/s")
    ax[0].set_title("average wheel speed")
    for a, series, title, key in ((ax[1], d_ia, r"IA: $\omega^\Delta_{12-34}$", "ia"),
                                  (ax[2], d_f, r"IW front: $\omega^\Delta_{12}$", "iw_front"),
                                  (ax[3], d_r, r"IW rear: $\omega^\Delta_{34}$", "iw_rear")):
        a.plot(t, series, color="k")
        dref = _find_col(trace, "ref_", (key,), ("rate",) + (("iw",) if key == "ia" else ()))
        if dref is not None:
            a.plot(t, dref, color="grey", ls="--", lw=1)
        for s in (1, -1):
            a.axhline(s * lb, color="green", lw=0.8)
            a.axhline(s * ub, color="green", lw=0.8)
        a.set_title(title)
        a.set_ylabel("rad/s")
    for i, c in enumerate(("tab:blue", "tab:orange", "tab:green", "tab:red"), start=1):
        tb = _col(trace, f"req_T_b{i}", f"req_u_b{i}", f"T_b{i}")
        if tb is not None:
            ax[4].plot(t, tb, color=c, label=f"$T_{{b{i}}}$")
    ax[4].set_title("brake torque (request)" if "req_T_b1" in trace or "req_u_b1" in trace
                    else "brake torque (actuated)")
    ax[4].set_ylabel("N m")
    ax5b = ax[5].twinx()
    if "T_e" in trace:
        ax[5].plot(t, trace["T_e"], color="tab:purple", label="$T_e$ delivered")
    if "driver_T_e" in trace:
        ax[5].plot(t, trace["driver_T_e"], color="tab:grey", ls=":", label="driver request")
    req = _col(trace, "req_T_e", "req_u_e")
    override = trace.get("req_engine_override")
    if req is not None:
        shown = req if override is None else [q if o > 0.5 else math.nan for q, o in zip(req, override)]
        ax[5].plot(t, shown, color="tab:purple", ls="--", lw=1, label="controller request")
    C.legend(ax[5], fontsize=7, loc="lower left")
    ax[5].set_ylabel("engine torque [N m]", color="tab:purple")
    if v is not None:
        ax5b.plot(t, [x * 3.6 for x in v], color="k", lw=1)
    ax5b.set_ylabel("v [km/h]")
    ax[5].set_title("engine torque and vehicle speed")
    ev = _events(metrics)
    for a in ax:
        for e in ev:
            a.axvline(e, color="grey", ls="--", lw=0.8)
        a.grid(True, alpha=0.3)
    C.legend(ax[0], fontsize=8)
    C.legend(ax[4], fontsize=8)
    if ev:
        lo = max(min(t), ev[0] - 1.0)
        hi = min(max(t), ev[-1] + 1.0) if metrics.get("synchronized") else max(t)
        if hi > lo:
            ax[0].set_xlim(lo, hi)
    for a in ax[4:]:
        a.set_xlabel("t [s]")
    fig.suptitle(suptitle + ("" if metrics.get("synchronized")
                          else f" (not synchronized: {metrics.get('failure')})"))
    return fig, notes


def fig_representative(study: Path, road: str, controller: str, out: Path) -> list[str]:
    """The study's Figs. 5.2-5.4 (and the gravel counterparts): the representative run of
    `controller` on `road`, saved to `out`; returns the notes."""
    trace, metrics, config = _representative(study, road, controller)
    fig, notes = draw(trace, metrics, config,
                      f"{C.CONTROLLER_TITLES.get(controller, controller)} on the {C.ROAD_TITLES[road]} road")
    C.save(fig, out)
    return notes


def _run_of(result):
    """(trace, metrics, config) of a Result-like object or a run directory."""
    if isinstance(result, (str, os.PathLike)):
        d = Path(result)
        if not d.is_dir():
            raise C.MissingData(f"{d} is not a run directory")
        if (d / "trace.csv").is_file():
            trace = C.load_trace(d / "trace.csv")
        elif (d / "trace.mat").is_file():
            trace = load_trace_mat(d / "trace.mat")
        else:
            raise C.MissingData(f"{d} has neither trace.csv nor trace.mat")
        return trace, C.load_json(d / "metrics.json"), C.load_toml(d / "config.toml")
    if not hasattr(result, "trace") or not hasattr(result, "metrics"):
        raise TypeError("difflock.plot.trace: expected a run directory or an object with .trace "
                        f"and .metrics (difflock.simulate's Result), got {type(result).__name__}")
    config = getattr(result, "config", None) or {}
    if isinstance(config, str):  # Result.config: the resolved config.toml text
        config = _parse_toml(config)
    return dict(result.trace), dict(result.metrics), config


def _parse_toml(text: str) -> dict:
    try:
        import tomllib
    except ImportError:  # Python < 3.11: the window and radius fall back to the defaults
        return {}
    return tomllib.loads(text)


def load_trace_mat(path: Path) -> dict:
    """The columns of a trace.mat (difflock simulate --trace-format mat) by their trace.csv
    names, as 1-D numpy arrays (the phase column as a str array); needs scipy."""
    import numpy as np
    import scipy.io
    m = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    text = lambda x: x if isinstance(x, str) else "".join(np.asarray(x).ravel().tolist())
    out = {}
    for csv_name, var in m["trace_columns"]:
        v = np.atleast_1d(m[text(var)])
        out[text(csv_name)] = (np.array([text(x) for x in v]) if v.dtype == object
                               else v.astype(np.float64))
    return out


def _title(metrics: dict, config: dict) -> str:
    sim = config.get("sim", {}) if isinstance(config.get("sim"), dict) else {}
    scen = config.get("scenario", {}) if isinstance(config.get("scenario"), dict) else {}
    controller = sim.get("controller")
    name = scen.get("name")
    who = C.CONTROLLER_TITLES.get(controller, controller) if controller else "run"
    return f"{who} on {name}" if name else who


def trace(result, *, title: str | None = None, out: str | os.PathLike | None = None):
    """Figs. 5.2-5.4 of the thesis for one run: the average wheel speed with 0 % slip and
    the reference, the IA and IW speed differences with the engagement window, brake
    torques, engine torque and vehicle speed, dashed lines at activation and the locks.

    `result` is what difflock.simulate returns (anything with .trace, a mapping from
    trace.csv column names to 1-D arrays, and .metrics, the metrics.json dict; .config, the
    resolved config.toml text or a parsed dict, is used when present), or the path of a run
    directory (`difflock simulate --out DIR`: trace.csv or trace.mat, metrics.json,
    config.toml). Returns the matplotlib Figure; with `out`, also saves it there as PNG.
    Raises difflock.plot.MissingData when the trace lacks t or omega_1..omega_4."""
    tr, metrics, config = _run_of(result)
    fig, _notes = draw(tr, metrics, config, title if title is not None else _title(metrics, config))
    if out is not None:
        C.save(fig, Path(out), close=False)
    return fig




def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    out = []
    for n, c in (("5_2", "lqr"), ("5_3", "mpc"), ("5_4", "smc")):
        out.append((C.Figure(f"fig{n}_{c}_split_mu",
                             f"Fig. {n.replace('_', '.')}: {C.CONTROLLER_TITLES[c]} on split-friction",
                             "States with the engagement window (green), 0 % slip (red), brake and engine "
                             "torque, and vehicle speed with the representative tuning."),
                    lambda study, out, c=c: fig_representative(study, "split_mu", c, out)))
    for c in C.CONTROLLERS:
        out.append((C.Figure(f"rep_{c}_gravel", f"{C.CONTROLLER_TITLES[c]} on gravel (representative tuning)",
                             "The representative run on the gravel road, drawn like Figs. 5.2-5.4."),
                    lambda study, out, c=c: fig_representative(study, "gravel", c, out)))
    return out
