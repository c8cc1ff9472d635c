"""difflock.dask.study against `difflock study --no-report`: the whole study (6 877 runs) twice,
minutes on 2 cores, so it runs only with DIFFLOCK_SLOW=1 (CTest python_dask_study, label
soak, outside the default suite). The quick suite covers the same plan/run/assemble path
through difflock.dask.sweep and StudyJob's planning (test_study_job_plan)."""

import json
import os
from pathlib import Path

import pytest
from conftest import run_cli

import difflock
import difflock.dask

distributed = pytest.importorskip("distributed")

TIMING = {"jobs", "simulation_wall_s", "runs_per_s"}


def files(root):
    return sorted(p.relative_to(root) for p in Path(root).rglob("*") if p.is_file())


def test_study_job_plan(tmp_path):
    job = difflock._native().StudyJob(str(tmp_path / "s"))
    specs = job.specs()
    assert len(specs) > 1000  # the plan of `difflock study` (6 877 runs at this commit)
    assert sum(1 for s in specs if s[4]) == 7  # 6 representative runs + the estimator run
    assert all(s[4].startswith(str(tmp_path)) for s in specs if s[4])
    del job  # not finished: the staging directory goes, nothing is left behind
    assert not (tmp_path / "s").exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.environ.get("DIFFLOCK_SLOW") != "1", reason="whole study: DIFFLOCK_SLOW=1")
def test_dask_study_equals_cli(exe, tmp_path):
    run_cli(exe, "study", "--no-report", "--out", tmp_path / "cli")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                  silence_logs=40) as cluster, distributed.Client(cluster) as c:
        difflock.dask.study(c, tmp_path / "dask")
    a, b = tmp_path / "cli", tmp_path / "dask"
    assert files(a) == files(b)
    for rel in files(a):
        if rel.name == "study.json":
            ja, jb = json.loads((a / rel).read_text()), json.loads((b / rel).read_text())
            assert {k: v for k, v in ja.items() if k not in TIMING} == \
                   {k: v for k, v in jb.items() if k not in TIMING}
        else:
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
