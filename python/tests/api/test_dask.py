"""difflock.dask on a LocalCluster of 2 worker processes (loopback only)."""

import os
import signal
import threading
import time

import pytest

import difflock
import difflock.dask

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address="127.0.0.1:0", worker_dashboard_address=None,
        silence_logs=40)
    c = distributed.Client(cluster)
    c.wait_for_workers(2, timeout=60)
    yield c
    c.close()
    cluster.close()


def test_sweep_identical_to_local(client, small_grid):
    local = difflock.sweep("split-mu", "smc", grid=small_grid, overrides={"smc.q2": 500})
    for chunk in (None, 1, 3):
        rows = difflock.dask.sweep(client, "split-mu", "smc", grid=small_grid, chunk=chunk,
                                   overrides={"smc.q2": 500})
        assert rows == local
    with pytest.raises(difflock.InputError):
        difflock.dask.sweep(client, "split-mu", "smc", grid="no-such-grid")
    with pytest.raises(ValueError, match="chunk"):
        difflock.dask.sweep(client, "split-mu", "smc", grid=small_grid, chunk=0)


def _tasks_in_memory(dask_scheduler):
    return sum(ts.state == "memory" for ts in dask_scheduler.tasks.values())


def test_worker_killed_mid_sweep(client, tmp_path):
    # 3 x 3 x 2 SMC tunings, one run per task: long enough to kill a worker in the middle.
    grid = tmp_path / "grid.toml"
    grid.write_text(
        'controller = "smc"\n'
        + "".join(f'[[axis]]\nkey = "smc.k{i}"\nmin = 5\nmax = 50\nn = {n}\nspacing = "linear"\n'
                  for i, n in ((1, 3), (2, 3), (3, 2)))
        + '[fixed]\n"smc.phi_radps" = 2.5\n')
    local = difflock.sweep("gravel", "smc", grid=grid)
    result = {}

    def work():
        result["rows"] = difflock.dask.sweep(client, "gravel", "smc", grid=grid, chunk=1)

    t = threading.Thread(target=work)
    t.start()
    deadline = time.monotonic() + 60
    while client.run_on_scheduler(_tasks_in_memory) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    still_running = t.is_alive()
    os.kill(victim, signal.SIGKILL)
    t.join(120)
    assert still_running, "the sweep finished before a worker could be killed"
    assert not t.is_alive()
    assert result["rows"] == local
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_no_workers_is_a_clear_error(small_grid):
    with distributed.LocalCluster(n_workers=0, host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0", silence_logs=40) as cluster, \
            distributed.Client(cluster) as c:
        with pytest.raises(RuntimeError, match="no workers"):
            difflock.dask.sweep(c, "split-mu", "smc", grid=small_grid)
