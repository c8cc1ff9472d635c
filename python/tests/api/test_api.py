"""difflock.simulate / sweep / analyze_model / InputError against the CLI, bit for bit."""

import threading
import time

import numpy as np
import pytest
from conftest import load_json, read_trace_csv, run_cli, same_bits, without_timing

import difflock


@pytest.mark.parametrize(
    "scenario,controller,engine_mode",
    [("split-mu", "smc", None), ("gravel", "lqr", "driver-hold")],
)
def test_simulate_equals_cli(exe, tmp_path, scenario, controller, engine_mode):
    args = ["simulate", "--scenario", scenario, "--controller", controller]
    if engine_mode:
        args += ["--engine-mode", engine_mode]
    run_cli(exe, *args, "--set", "driver.kp_Nm_per_mps=900", "--out", tmp_path / "cli")
    r = difflock.simulate(scenario, controller, engine_mode, overrides={"driver.kp_Nm_per_mps": 900})

    cli = read_trace_csv(tmp_path / "cli" / "trace.csv")
    assert list(r.trace) == list(cli)
    for name, texts in cli.items():
        ours = r.trace[name]
        assert len(ours) == len(texts), name
        if name == "phase":
            assert ours.dtype.kind == "U" and list(ours) == texts
        else:
            assert ours.dtype == np.float64, name
            assert same_bits(ours, [float(t) for t in texts]), name
    assert without_timing(r.metrics) == without_timing(load_json(tmp_path / "cli" / "metrics.json"))
    assert set(r.metrics["timing"]) == {"controller_step_mean_s", "controller_step_max_s", "ecu_ticks"}
    assert r.config == (tmp_path / "cli" / "config.toml").read_text()


def test_to_pandas_and_rerun_from_config(tmp_path):
    r = difflock.simulate("split-mu", "mpc")
    df = r.to_pandas()
    assert list(df.columns) == list(r.trace)
    assert len(df) == len(r.trace["t"])
    # config is the fully resolved configuration: run from it, the same trace comes back.
    cfg = tmp_path / "config.toml"
    cfg.write_text(r.config)
    again = difflock.simulate(cfg, controller=None)
    assert all(same_bits(again.trace[k], r.trace[k]) for k in r.trace if k != "phase")
    assert without_timing(again.metrics) == without_timing(r.metrics)


def test_input_error_carries_cli_message(exe, tmp_path):
    cli = run_cli(exe, "simulate", "--set", "truck.mass_kg=-1", "--out", tmp_path / "o", check=False)
    assert cli.returncode == 2
    with pytest.raises(difflock.InputError) as e:
        difflock.simulate("split-mu", "smc", overrides={"truck.mass_kg": -1})
    assert cli.stderr.strip() == "difflock: " + str(e.value)
    assert e.value.key == "truck.mass_kg"
    assert isinstance(e.value, ValueError)

    bad = tmp_path / "bad.toml"
    bad.write_text('base = "split-mu"\n[truck]\nmass_kgg = 1\n')
    with pytest.raises(difflock.InputError) as e:
        difflock.simulate(bad)
    assert e.value.file == str(bad) and e.value.line == 3 and "mass_kgg" in e.value.key
    cli = run_cli(exe, "simulate", "--scenario", bad, "--out", tmp_path / "o", check=False)
    assert cli.stderr.strip() == "difflock: " + str(e.value)

    with pytest.raises(difflock.InputError, match="needs a controller"):
        difflock.simulate(controller="none", engine_mode="free")
    with pytest.raises(difflock.InputError):
        difflock.sweep("split-mu", "smc", grid="no-such-grid")
    with pytest.raises(difflock.InputError, match="swept"):
        difflock.sweep("split-mu", "smc", overrides={"smc.k1": 3})
    with pytest.raises(difflock.InputError):
        difflock.analyze_model("7x7")


def test_sweep_equals_cli(exe, tmp_path, small_grid):
    out = tmp_path / "sweep"
    run_cli(exe, "sweep", "--scenario", "gravel", "--controller", "smc", "--grid", small_grid,
            "--set", "smc.q2=500", "--jobs", "2", "--out", out)
    expected = difflock._rows((out / "runs.csv").read_text())
    rows = difflock.sweep("gravel", "smc", grid=small_grid, jobs=1, overrides={"smc.q2": 500})
    assert rows == expected
    assert len(rows) == 4 and [r["run"] for r in rows] == [0, 1, 2, 3]
    assert rows[0]["label"] == "gravel/smc/000" and rows[3]["smc.k1"] == 50.0
    assert all(r["smc.q2"] == 500.0 for r in rows)
    assert isinstance(rows[0]["synchronized"], bool)
    # the rows' metrics are what simulate computes for the same tuning
    one = difflock.simulate("gravel", "smc", overrides={
        "smc.q1": 1, "smc.q2": 500, "smc.q3": 1, "smc.phi_radps": 2.5, "smc.k1": 50, "smc.k2": 50})
    assert rows[3]["t_sync_s"] == one.metrics["t_sync_s"]


def test_analyze_model_equals_cli(exe):
    import json

    cli = json.loads(run_cli(exe, "analyze", "model", "--layout", "6x4", "--locks", "ia",
                             "--format", "json").stdout)
    m = difflock.analyze_model("6x4", locks=["ia"])
    for k, v in cli.items():
        if isinstance(m[k], np.ndarray):
            assert m[k].dtype == np.float64 and m[k].tolist() == v, k
        else:
            assert m[k] == v, k
    assert m["B"].shape == (4, 5)


def test_gil_released_during_sweep(small_grid):
    done = threading.Event()

    def work():
        difflock.sweep("split-mu", "smc", grid=small_grid, jobs=1)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    spins = 0
    while not done.is_set():
        spins += 1
        time.sleep(0)
    t.join()
    # With the GIL held by C++ for the whole sweep this loop could not run at all.
    assert spins > 100
