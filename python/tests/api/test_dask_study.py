"""difflock.dask.study against `difflock study --no-report`: the whole study (15 067 runs) twice,
minutes on 2 cores, so it runs only with DIFFLOCK_SLOW=1 (CTest python_dask_study, label
soak, outside the default suite). The quick suite covers the same plan/run/assemble path
through difflock.dask.sweep, StudyJob's planning (test_study_job_plan), its two stages
driven with closed-form results (test_study_job_stages; the C++ side of the stages, which
the CLI drives too, is tests/study/test_whole_study.cpp) and difflock.dask.study itself on an
in-process cluster with closed-form runs (test_dask_study_two_stages_equal_in_process)."""

import json
import os
import zlib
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
    assert len(specs) > 1000  # stage 1 of `difflock study` (the study and the campaign)
    assert sum(1 for s in specs if s[4]) == 7  # 6 representative runs + the estimator run
    assert all(s[4].startswith(str(tmp_path)) for s in specs if s[4])
    del job  # not finished: the staging directory goes, nothing is left behind
    assert not (tmp_path / "s").exists()
    assert list(tmp_path.iterdir()) == []


def fixture_result(i):
    """Closed-form metrics of run i (as tests/study/test_whole_study.cpp): synchronizes
    unless i % 5 is 3 (timeout) or 4 (never activated)."""
    j, t = i % 5, 0.5 + (i % 13) * 0.1
    return json.dumps({
        "synchronized": j < 3,
        "t_start_s": None if j == 4 else 1.0,
        "t_sync_s": t if j < 3 else None,
        "v_loss_mps": 0.2 * t if j < 3 else None,
        "failure": None if j < 3 else ("aborted:timeout" if j == 3 else "never_activated"),
    }), []


def test_study_job_stages(tmp_path):
    seen = []

    def run(specs):
        first = sum(seen)
        seen.append(len(specs))
        return [fixture_result(first + i) for i in range(len(specs))]

    core = difflock._native()
    out = difflock._run_study(core, tmp_path / "s", False, 2, run)
    assert len(seen) == 2  # the study with the campaign, then the authority map
    assert seen[1] > 0
    study = json.loads((tmp_path / "s" / "study.json").read_text())
    assert study["runs"] == sum(seen)
    assert study["jobs"] == 2
    assert "authority_wall_s" in study["robustness"]
    for f in ("robustness/summary.csv", "robustness/authority.csv", "robustness/report.md"):
        assert (Path(out) / f).is_file(), f
    job = core.StudyJob(str(tmp_path / "t"))
    with pytest.raises(ValueError, match="stage 1 has"):
        job.submit([fixture_result(0)], 0.0)
    with pytest.raises(ValueError, match="no results yet"):
        job.finish("{}")


def label_result(spec):
    """Closed-form result keyed by the run's label (plan order differs between stages)."""
    return fixture_result(zlib.crc32(spec[0].encode()))


def test_dask_study_two_stages_equal_in_process(tmp_path, monkeypatch):
    # The study's plan, staging and assembly through difflock.dask.study on a real
    # (in-process) cluster, with the simulator replaced by closed-form results so the quick
    # suite can afford all 15 000 runs; the simulator path is test_dask_study_equals_cli.
    monkeypatch.setattr(difflock.dask, "run_chunk",
                        lambda specs: [label_result(s) for s in specs])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None, silence_logs=40) as cluster, \
            distributed.Client(cluster) as c:
        difflock.dask.study(c, tmp_path / "dask", chunk=2000)
    difflock._run_study(difflock._native(), tmp_path / "local", False, 2,
                        lambda specs: [label_result(s) for s in specs])
    a, b = tmp_path / "local", tmp_path / "dask"
    assert (a / "robustness" / "authority.csv").is_file()
    assert files(a) == files(b)
    for rel in files(a):
        if rel.name != "study.json":
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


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
            for j in (ja, jb):
                j["robustness"].pop("authority_wall_s")  # a wall time, like TIMING
            assert {k: v for k, v in ja.items() if k not in TIMING} == \
                   {k: v for k, v in jb.items() if k not in TIMING}
        else:
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
