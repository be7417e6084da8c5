"""The slowest tests of a run, from pytest's JUnit reports: ``python tests/support/slowest.py XML... [--top N]``.

Prints a Markdown table (the README's testing section holds the last clean-clone run's),
the totals and the count; ``--by-cpu`` sorts by CPU time instead (what two cores run out of). A test's time includes its share of module fixtures, as pytest
reports it (the first test of a module with a shared bring-up carries the bring-up).
"""
from __future__ import annotations

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def cases(paths: list[Path]) -> list[tuple[float, float, str]]:
    """(wall s, CPU s, test id) per test; CPU is the ``cpu_s`` property tests/conftest.py records
    (this process and the processes the test started), NaN where a report lacks it."""
    out = []
    for path in paths:
        if not path.is_file():
            continue
        for case in ET.parse(path).getroot().iter("testcase"):
            module = case.get("classname", "").replace(".", "/")
            cpu = next((float(p.get("value")) for p in case.iter("property") if p.get("name") == "cpu_s"), math.nan)
            out.append((float(case.get("time", 0.0)), cpu, f"{module}.py::{case.get('name')}"))
    return sorted(out, reverse=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", nargs="+", type=Path)
    parser.add_argument("--top", type=int, default=20)
    parser.add_argument("--by-cpu", action="store_true", help="sort by CPU seconds")
    args = parser.parse_args(argv)
    rows = cases(args.reports)
    if args.by_cpu:
        rows.sort(key=lambda r: -r[1] if r[1] == r[1] else 0.0)
    if not rows:
        print("no JUnit reports with tests", file=sys.stderr)
        return 1
    total, cpu = sum(r[0] for r in rows), sum(r[1] for r in rows if r[1] == r[1])
    print(f"\n{len(rows)} tests, {total:.0f} s of test time, {cpu:.0f} s of CPU; "
          f"the {min(args.top, len(rows))} slowest:\n")
    print("| wall s | CPU s | test |\n|---:|---:|---|")
    for seconds, cpu_s, name in rows[:args.top]:
        print(f"| {seconds:.1f} | {cpu_s:.1f} | `{name}` |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
