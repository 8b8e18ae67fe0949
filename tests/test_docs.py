"""The README and the docs pages: every relative link and image points to an existing file, and every
anchor to an existing section (with the slug that both mkdocs and GitHub give the heading)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^\s*(```|~~~)")


def _prose(text: str) -> str:
    """The text without fenced code blocks and inline code spans (links there are not links)."""
    out, fenced = [], False
    for line in text.split("\n"):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            out.append(re.sub(r"`[^`]*`", "", line))
    return "\n".join(out)


def _slugs(path: Path) -> set[str]:
    """Anchors of the headings of a Markdown file; only those on which mkdocs' and GitHub's slugs agree."""
    anchors = set()
    for line in _prose(path.read_text()).split("\n"):
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        title = re.sub(r"[*_]{1,2}([^*_]+)[*_]{1,2}", r"\1", m.group(1)).replace("`", "")
        mkdocs = re.sub(r"[-\s]+", "-", re.sub(r"[^\w\s-]", "", title).strip().lower())
        github = re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")
        if mkdocs == github:
            anchors.add(mkdocs)
    return anchors


def _links(page: Path):
    for target in LINK.findall(_prose(page.read_text())):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
            continue
        yield target


def test_pages_exist():
    """The pages the README and the navigation of mkdocs.yml name."""
    required = "index quickstart commands physics method validation j2 performance reliability distributed"
    required += " differentiability testing api"
    names = {p.stem for p in PAGES}
    assert set(required.split()) <= names, set(required.split()) - names
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in PAGES[1:]:
        assert f": {page.name}" in nav, f"{page.name} is not in the nav of mkdocs.yml"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    broken = []
    for target in _links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target}: no file {dest.relative_to(ROOT) if dest.is_relative_to(ROOT) else dest}")
        elif anchor and dest.suffix == ".md" and anchor not in _slugs(dest):
            broken.append(f"{target}: no section #{anchor} in {dest.relative_to(ROOT)}")
    assert not broken, f"{page.relative_to(ROOT)}: broken links:\n" + "\n".join(broken)


def test_link_pattern_finds_links_and_images():
    text = "see [a](docs/x.md#y), ![fig](docs/f.png) and [web](https://e.org), not `[c](z.md)`"
    assert LINK.findall(_prose(text)) == ["docs/x.md#y", "docs/f.png", "https://e.org"]


def test_readme_is_a_front_door():
    assert len((ROOT / "README.md").read_text().split("\n")) <= 201  # at most 200 lines (and a final newline)


def test_no_citation_of_a_file_users_do_not_have():
    """Code, tests, benchmarks and notebooks cite the theory page docs/physics.md, not ../shared/."""
    for folder in ("jaxdsmc", "benchmarks", "tests", "notebooks"):
        for f in (ROOT / folder).rglob("*"):
            if f.suffix in (".py", ".ipynb", ".md") and f.name != "test_docs.py":
                assert "../shared" not in f.read_text(), f
                for line in f.read_text().split("\n"):
                    if "physics.md" in line:
                        assert "docs/physics.md" in line or "physics_md" in line, (f, line)
