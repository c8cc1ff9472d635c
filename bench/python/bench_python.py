"""Timings of the Python package (not a test; numbers depend on the machine's load).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_python.py [tick|dask|all]

tick: wall time per ECU tick of a Python controller in the loop against the built-in
      'none' controller (RunOptions::measure_controller_time, metrics.json "timing"), for a
      controller that commands nothing and one that reads the inputs and returns a dict.
dask: runs per second of the 125-run SMC thesis sweep on split-mu (best of 2): the local
      C++ thread pool with 1 and 2 threads, and a LocalCluster of 1 and 2 single-threaded
      worker processes with the default chunk and chunk=1; the per-task overhead as the
      round trip of 200 no-op tasks.
"""

import sys
import time

import difflock


class Passive:
    def step(self, inp):
        return None


class Reader:
    def step(self, inp):
        w = inp.wheel_speed_radps
        spin = max(0.0, float(w[2] - w[3]))
        return {"brake_request_Nm": [0.0, 0.0, 400.0 * spin, 0.0], "engine_override": False}


def tick():
    # The least disturbed of several runs: on a loaded machine a few preemptions inside
    # timed ticks dominate a run's mean.
    def per_tick(controller, repeats=9):
        means = []
        for _ in range(repeats):
            m = difflock.simulate("split-mu", controller=controller).metrics["timing"]
            means.append(m["controller_step_mean_s"])
        return min(means), m["ecu_ticks"]

    base, ticks = per_tick("none")
    for name, c in (("passive", Passive()), ("reader", Reader())):
        t, _ = per_tick(c)
        print(f"tick {name}: {t * 1e6:.2f} us/tick (none: {base * 1e6:.3f} us/tick; "
              f"overhead {(t - base) * 1e6:.2f} us/tick over {ticks} ticks)")
    smc, _ = per_tick("smc")
    print(f"tick smc (C++ core, for scale): {smc * 1e6:.2f} us/tick")


def _best(f, repeats=2):
    """Shortest wall time of `repeats` calls: the least disturbed by other load."""
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    return best


def dask():
    import distributed

    import difflock.dask

    n = len(difflock.sweep("split-mu", "smc", jobs=2))
    for jobs in (1, 2):
        dt = _best(lambda: difflock.sweep("split-mu", "smc", jobs=jobs))
        print(f"local thread pool jobs={jobs}: {n / dt:.1f} runs/s ({dt:.2f} s)")
    for workers in (1, 2):
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                      host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                      silence_logs=40) as cluster, \
                distributed.Client(cluster) as client:
            client.wait_for_workers(workers)
            difflock.dask.sweep(client, "split-mu", "smc", grid="thesis", chunk=25)  # warm up
            noop = 200
            dt = _best(lambda: client.gather(client.map(abs, range(noop), pure=False)))
            print(f"dask workers={workers}: {noop} no-op tasks {dt / noop * 1e3:.2f} ms/task")
            for chunk in (None, 1):
                dt = _best(lambda: difflock.dask.sweep(client, "split-mu", "smc", chunk=chunk))
                size = chunk or difflock.dask.default_chunk(n, workers)
                tasks = -(-n // size)
                print(f"dask workers={workers} chunk={size} ({tasks} tasks): "
                      f"{n / dt:.1f} runs/s ({dt:.2f} s)")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    if what in ("tick", "all"):
        tick()
    if what in ("dask", "all"):
        dask()
