"""Record every Prolog request and answer of a run, for bench/prolog_replay.pl.

Why: a recorded run replays into a bare ``swipl`` with any version of prolog/, so a change
to the rules can be profiled (``profile/1``, inferences, CPU time per request) and checked
answer for answer against the recording — the verdicts of a whole benchmark, byte for byte.

    python bench/prolog_record.py OUT.jsonl -- bench [--generated 200 --seed 4242 --jobs 1]
    python bench/prolog_record.py OUT.jsonl --http-episodes 400

The first form runs ``recover <args>`` in this process (use ``--jobs 1`` with
``--generated``: worker processes are not recorded); the second the HTTP bench's in-process
cup-to-sink episodes (``http_bench.kb_baseline``). Each line of OUT is ``[request, answer]``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    out_path = argv[0]
    from recover import bridge

    original = bridge._Engine.call
    fh = open(out_path, "w", encoding="utf-8")

    def call(self: Any, request_text: str, seconds: float) -> str:
        answer = original(self, request_text, seconds)
        if '"op": "ping"' not in request_text:
            fh.write(json.dumps([request_text, answer]) + "\n")
        return answer

    bridge._Engine.call = call  # type: ignore[method-assign]
    try:
        if len(argv) >= 3 and argv[1] == "--http-episodes":
            sys.path.insert(0, str(REPO / "bench"))
            import http_bench

            print(http_bench.kb_baseline(int(argv[2])))
            return 0
        from recover_client.cli import main as cli_main

        return int(cli_main(argv[argv.index("--") + 1:]) or 0)
    finally:
        fh.close()


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
