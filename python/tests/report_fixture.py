"""TEST FIXTURE: the synthetic study (synthetic_study.py) with its report drawn once.

Every report test reads the same study and the same report: CTest's report_fixture test
draws it once (`/usr/bin/python3 report_fixture.py DIR`, FIXTURES_SETUP) and the report
tests, run in parallel, find it through DIFFLOCK_REPORT_FIXTURE=DIR; run on their own
(unittest discover, pytest) they draw it once per process into a temporary directory.
DIR/fixture.json records what make_report returned (figures and findings) and is written
last, so its presence means the fixture is complete.
"""

from __future__ import annotations

import atexit
import dataclasses
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from difflock.plot import report as R  # noqa: E402
from synthetic_study import write_synthetic_study  # noqa: E402

_MARK = "fixture.json"
_cached: dict | None = None


def make(root: Path) -> dict:
    """Writes the study to ROOT/study and draws its report (the default, parallel, worker
    count); returns the fixture record."""
    root = Path(root)
    if root.exists():
        if any(root.iterdir()) and not (root / _MARK).is_file() and not (root / "study").is_dir():
            raise SystemExit(f"report_fixture: {root} is not a fixture directory; not replacing it")
        shutil.rmtree(root)
    study = write_synthetic_study(root / "study")
    html, figures, findings = R.make_report(study)
    rec = {"study": str(study), "html": str(html),
           "figures": [dict(dataclasses.asdict(f), path=str(f.path) if f.path else None) for f in figures],
           "findings": [dataclasses.asdict(f) for f in findings]}
    (root / _MARK).write_text(json.dumps(rec))
    return rec


def fixture() -> dict:
    """The fixture record: from DIFFLOCK_REPORT_FIXTURE, else drawn once for this process."""
    global _cached
    if _cached is None:
        env = os.environ.get("DIFFLOCK_REPORT_FIXTURE")
        if env:
            mark = Path(env) / _MARK
            if not mark.is_file():
                raise RuntimeError(f"DIFFLOCK_REPORT_FIXTURE={env}: no {_MARK} (run report_fixture first)")
            _cached = json.loads(mark.read_text())
        else:
            tmp = tempfile.TemporaryDirectory(prefix="difflock_report_fixture_")
            atexit.register(tmp.cleanup)
            _cached = make(Path(tmp.name) / "fixture")
    return _cached


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: report_fixture.py DIR", file=sys.stderr)
        sys.exit(2)
    make(Path(sys.argv[1]))
