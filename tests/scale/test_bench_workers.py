"""bench/http_bench.py --workers N reaches `recover serve --workers N` (the PERFORMANCE.md
rows say how many workers they measured). No timing is asserted."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from scale_support import REPO, child_env


def test_the_bench_runs_two_workers_and_says_so(tmp_path: Path) -> None:
    out = tmp_path / "levels.json"
    done = subprocess.run(
        [sys.executable, str(REPO / "bench" / "http_bench.py"), "--workers", "2", "--levels",
         "1,2", "--steps", "4", "--no-kb-baseline", "--json", str(out)],
        env=child_env(HF_HUB_OFFLINE="1", TRANSFORMERS_OFFLINE="1"), cwd=REPO,
        capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = json.loads(out.read_text())
    assert [r["workers"] for r in rows] == [2, 2]
    assert all(r["errors"] == 0 and r["steps"] >= 4 for r in rows), rows
    assert "(workers: 2)" in done.stdout
