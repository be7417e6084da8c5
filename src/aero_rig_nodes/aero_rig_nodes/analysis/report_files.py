"""The end of every report: the runs' verdicts and warnings put first, then summary.md and
summary.json written (the quarter-car report and the 7-post one alike)."""
from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["write_summary"]


def write_summary(out: Path, summary: dict, records: Sequence, labels: Sequence[str],
                  markdown: Callable[[dict], str], say: Callable[[str], None]) -> dict:
    """A run the supervisor did not pass is analysed only on request, and every report says
    so first (the records' ``run_banner``); each run's verdict goes in as it was stored."""
    warnings = [str(r.meta["run_banner"]) for r in records if r.meta.get("run_banner")]
    summary["verdicts"] = {label: r.meta.get("run_verdict") for label, r in zip(labels, records)}
    if warnings:
        summary["warnings"] = warnings
        summary["headline"] = warnings + summary["headline"]
    (out / "summary.md").write_text(markdown(summary), encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False), encoding="utf-8")
    say(f"report written to {out}")
    return summary
