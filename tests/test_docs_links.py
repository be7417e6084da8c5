"""The documentation points at things that exist: every relative link of the README and of
docs/*.md, and every ``docs/...`` page or ``DESIGN``-style file the code and the tests name."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
DOC_PATH = re.compile(r"\bdocs/[A-Za-z0-9_./-]+\.(?:md|png|csv)")


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def test_every_relative_link_of_the_docs_exists() -> None:
    pages = _pages()
    assert len(pages) >= 6
    missing = [(p.relative_to(ROOT), target) for p in pages for target in LINK.findall(p.read_text(encoding="utf-8"))
               if not target.startswith(("http://", "https://", "mailto:")) and not (p.parent / target).exists()]
    assert missing == []


def test_every_docs_path_the_code_names_exists() -> None:
    files = [*sorted((ROOT / "src").rglob("*.py")), *sorted((ROOT / "tests").rglob("*.py")), ROOT / "rig"]
    named = {(f.relative_to(ROOT), m) for f in files for m in DOC_PATH.findall(f.read_text(encoding="utf-8"))}
    assert len(named) >= 10  # the code does point at its docs
    missing = sorted((str(f), m) for f, m in named if not (ROOT / m.rstrip(".")).exists())
    assert missing == []


def test_no_reference_to_a_design_file_the_repository_does_not_hold() -> None:
    files = [*sorted((ROOT / "src").rglob("*.py")), *sorted((ROOT / "tests").rglob("*.py"))]
    offenders = [str(f.relative_to(ROOT)) for f in files if "DESIGN.md" in f.read_text(encoding="utf-8")
                 and f.name != "test_docs_links.py"]
    assert offenders == []
