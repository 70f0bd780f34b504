"""`recover bench --tasks …` compares with the paper on the pairs that ran (issue 13, item 6)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from test_judge import RECORD, TAXONOMY, _episode, _failed_step, bench, judge_pair


def _rows(*tasks: str) -> list[Any]:
    return [judge_pair({**RECORD, "failure": "DroppingObjFailure"},
                       _episode([_failed_step(3, "DroppingObjFailure")]), task=t,
                       taxonomy=TAXONOMY) for t in tasks]


def test_paper_on_all_pairs_is_the_papers_totals() -> None:
    pairs = [{"task": t, "failure": f} for t in bench.TASK_IDS
             for f in bench.DEFAULT_FAILURE_ORDER]
    same = bench.paper_on(pairs)
    assert (same["pairs"], same["recovered"], same["completed"]) == (90, 63, 43)


def test_a_subset_is_compared_on_the_same_pairs() -> None:
    # DroppingObjFailure (2) in T5 is 't' in Table 4, in T8 '*'
    report = bench.build_report("symbolic", _rows("T5", "T8"), [])
    same = bench.paper_on(report["pairs"])
    assert (same["pairs"], same["recovered"], same["completed"]) == (2, 2, 1)
    text = bench.render_table(report)
    assert "paper, same 2 pairs" in text
    assert "2/2 100.0%  (all 90: 63/90  70%)" in text
    assert "1/2 50.0%  (all 90: 43/90  48%)" in text


def test_plot_legend_tells_cells_apart_and_lists_only_what_ran(tmp_path: Path,
                                                               monkeypatch: Any) -> None:
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    saved: list[Figure] = []
    real = Figure.savefig

    def capture(self: Figure, *a: Any, **kw: Any) -> Any:
        saved.append(self)
        return real(self, *a, **kw)

    monkeypatch.setattr(Figure, "savefig", capture)
    bench.write_plot(bench.build_report("symbolic", _rows("T5"), []), tmp_path / "b.png")
    fig = saved[0]
    labels = [t.get_text() for leg in [*fig.legends, *(a.get_legend() for a in fig.axes)]
              if leg is not None for t in leg.get_texts()]
    assert "easy task" in labels and "complex task" not in labels
    handles = {t.get_text(): h for leg in fig.legends
               for t, h in zip(leg.get_texts(), leg.legend_handles, strict=True)}
    done, half = handles["recovered + completed"], handles["* recovered, not completed"]
    assert (done.get_facecolor(), done.get_hatch()) != (half.get_facecolor(), half.get_hatch())
    titles = [a.get_title() for a in fig.axes]
    assert any("rec 1/1" in t and "same pairs; all 90: 63/90" in t for t in titles), titles
