"""References to the project's own documents stay right: every ``docs/<file>.md`` the code, the
networks or the docs cite exists, a cited ``§N`` or ``"Section"`` is a heading of that file, every
relative link of README.md and docs/*.md resolves to a file and a heading anchor (GitHub's), and
nothing points at files outside the project."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SOURCES = sorted([*ROOT.glob("*.md"), *DOCS.glob("*.md"), ROOT / "Makefile", ROOT / "pyproject.toml",
                  *(p for d in ("neurosim", "benchmarks", "scripts", "robots", "tests")
                    for p in (ROOT / d).rglob("*") if p.suffix in (".py", ".yaml", ".md", ".js", ".html"))])
CITE = re.compile(r"docs/([A-Za-z0-9_-]+\.(?:md|png))")
SECTION = re.compile(r"docs/([A-Za-z0-9_-]+\.md)(?:,? ?§ ?(\d+)|, \"([^\"]+)\")")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def headings(path: Path) -> list[str]:
    out, fence = [], False
    for line in path.read_text().splitlines():
        if line.startswith("```"):
            fence = not fence
        elif not fence and (m := re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)):
            out.append(m.group(1))
    return out


def anchors(path: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens, -1, -2 for repeats."""
    seen: dict[str, int] = {}
    out = set()
    for h in headings(path):
        a = re.sub(r"[^\w\- ]", "", re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", h).strip().lower()).replace(" ", "-")
        n = seen.get(a, 0)
        seen[a] = n + 1
        out.add(a if n == 0 else f"{a}-{n}")
    return out


def test_the_sources_are_found():
    assert len(SOURCES) > 100 and ROOT / "neurosim" / "cli.py" in SOURCES


def test_every_cited_docs_file_exists():
    missing = [f"{p.relative_to(ROOT)}:{t[:m.start()].count(chr(10)) + 1}: docs/{m.group(1)}"
               for p in SOURCES for t in [p.read_text()] for m in CITE.finditer(t)
               if not (DOCS / m.group(1)).exists()]
    assert not missing


def test_every_cited_section_is_a_heading_of_its_file():
    wrong = []
    for p in SOURCES:
        t = p.read_text()
        for m in SECTION.finditer(t):
            doc = DOCS / m.group(1)
            if not doc.exists():
                continue                     # test_every_cited_docs_file_exists names it
            hs = headings(doc)
            number, title = m.group(2), m.group(3)
            ok = (any(h.startswith(f"{number}.") for h in hs) if number
                  else any(h.replace("`", "").startswith(title) for h in hs))
            if not ok:
                wrong.append(f"{p.relative_to(ROOT)}:{t[:m.start()].count(chr(10)) + 1}: {m.group(0)}")
    assert not wrong


@pytest.mark.parametrize("page", [ROOT / "README.md", *sorted(DOCS.glob("*.md"))], ids=lambda p: p.name)
def test_every_relative_link_resolves_to_a_file_and_a_heading(page):
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    broken = []
    for m in LINK.finditer(text):
        target = m.group(1)
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path) if path else page
        if not dest.exists():
            broken.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(f"{target}: no such heading")
    assert not broken


def test_nothing_points_outside_the_project():
    outside = re.compile(r"/work/|\.\./shared/|\bDESIGN\.md\b")
    found = [f"{p.relative_to(ROOT)}:{n}: {line.strip()[:80]}"
             for p in SOURCES if p != Path(__file__).resolve()
             for n, line in enumerate(p.read_text().splitlines(), 1) if outside.search(line)]
    assert not found
