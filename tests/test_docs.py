"""The README and the docs pages: every relative link and image points to an existing file, and every
anchor to an existing section (with the slug that both mkdocs and GitHub give the heading). The code, tests,
benchmarks and notebooks: every repository path they cite (``docs/physics.md``, ``benchmarks/...``) exists, and
every cited section (``docs/physics.md, "Collisions"`` or ``docs/physics.md#collisions``) is a heading there."""

import ast
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^\s*(```|~~~)")
# a repository path: a top-level folder of the project, then a file name with an extension
PATH = re.compile(r"(?<![\w./-])((?:docs|jaxdsmc|tests|benchmarks|notebooks)/[\w./-]*\w\.(?:md|png|py|json|csv|ipynb))")
# a cited section of a page: docs/page.md, "Title" (possibly across a line break) or docs/page.md#anchor
SECTION = re.compile(r'(docs/[\w-]+\.md)(?:,\s+"([^"]{1,80})"|#([\w-]+))')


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


def _titles(path: Path) -> list[str]:
    """The headings of a Markdown file, without emphasis and code marks."""
    titles = []
    for line in _prose(path.read_text()).split("\n"):
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            titles.append(re.sub(r"[*_]{1,2}([^*_]+)[*_]{1,2}", r"\1", m.group(1)).replace("`", ""))
    return titles


def _slugs(path: Path) -> set[str]:
    """Anchors of the headings of a Markdown file; only those on which mkdocs' and GitHub's slugs agree."""
    anchors = set()
    for title in _titles(path):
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


def _sources():
    """The files that may cite repository paths and sections: pages, code, tests, benchmarks, notebooks, CI."""
    files = [*PAGES, ROOT / "mkdocs.yml", ROOT / "pyproject.toml", ROOT / ".ci" / "run"]
    for folder in ("jaxdsmc", "tests", "benchmarks", "notebooks"):
        files += sorted(f for f in (ROOT / folder).rglob("*") if f.suffix in (".py", ".ipynb", ".md"))
    return [f for f in files if f.exists() and f.name != "test_docs.py" and ".ipynb_checkpoints" not in f.parts]


def _text(f: Path) -> str:
    """A file's text; a notebook's cell sources (its JSON escapes quotes)."""
    if f.suffix == ".ipynb":
        return "\n".join("".join(cell["source"]) for cell in json.loads(f.read_text())["cells"])
    return f.read_text()


def broken_citations(text: str, root: Path = ROOT) -> list[str]:
    """The repository paths cited in text that do not exist, and the cited sections that are no heading of their
    page (``docs/page.md, "Title"``, matched case-insensitively, or ``docs/page.md#anchor``)."""
    broken = [f"{p}: no such file" for p in sorted(set(PATH.findall(text))) if not (root / p).exists()]
    for page, title, anchor in SECTION.findall(text):
        path = root / page
        if not path.exists():
            continue  # already reported
        title = " ".join(title.split())
        if title and title.lower() not in {t.lower() for t in _titles(path)}:
            broken.append(f'{page}, "{title}": no such section')
        if anchor and anchor not in _slugs(path):
            broken.append(f"{page}#{anchor}: no such section")
    return broken


@pytest.mark.parametrize("source", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_cited_paths_and_sections_exist(source):
    broken = broken_citations(_text(source))
    assert not broken, f"{source.relative_to(ROOT)}: broken citations:\n" + "\n".join(broken)


def test_the_citation_check_fails_on_a_broken_citation():
    good = 'see docs/physics.md, "Collisions", docs/physics.md#statistics and `benchmarks/validation/j2_vs_n.py`'
    assert broken_citations(good) == []
    bad = 'docs/physics.md, "No such\n    section", docs/physics.md#nowhere, docs/nothing.png, tests/test_none.py'
    assert broken_citations(bad) == [
        "docs/nothing.png: no such file",
        "tests/test_none.py: no such file",
        'docs/physics.md, "No such section": no such section',
        "docs/physics.md#nowhere: no such section",
    ]
    assert broken_citations('docs/physics.md,\n    "Green-Kubo for the heat flux"') == []  # across a line break


def test_the_link_check_fails_on_a_broken_link(tmp_path, monkeypatch):
    page = tmp_path / "page.md"
    page.write_text("# Title\n\n[ok](#title), [bad](#nothing), [file](other.md), ![fig](fig.png)\n")
    (tmp_path / "other.md").write_text("# Other\n")
    monkeypatch.setattr(__import__(__name__), "ROOT", tmp_path)
    with pytest.raises(AssertionError) as failure:
        test_relative_links_resolve(page)
    assert "#nothing: no section" in str(failure.value) and "fig.png: no file" in str(failure.value)
    assert "other.md" not in str(failure.value).split("broken links:")[1]


def test_the_command_reference_lists_every_command_with_a_checkpoint():
    """docs/commands.md, "Checkpoints and many processes", names every command that has --checkpoint (it named
    four of the six: issue 35)."""
    from jaxdsmc import cli

    text = (ROOT / "docs" / "commands.md").read_text()
    listed = re.search(r"`--checkpoint PATH \[--checkpoint-every SECONDS\]` \(on ([^)]*)\)", text, re.S).group(1)
    commands = next(a for a in cli.build_parser()._actions if a.dest == "command").choices
    have = {name for name, p in commands.items() if any(a.dest == "checkpoint" for a in p._actions)}
    assert set(re.findall(r"`(\w+)`", listed)) == have


def test_distributed_and_reliability_pages_list_every_command_with_the_flags():
    """docs/distributed.md names every command with the multi-process flags and docs/reliability.md ("Resume")
    every command with --checkpoint (each named four of the six: issue 35)."""
    from jaxdsmc import cli

    commands = next(a for a in cli.build_parser()._actions if a.dest == "command").choices
    for page, pattern, dest in (
        ("distributed.md", r"Every long-running command \(([^;)]*)", "coordinator"),
        (
            "reliability.md",
            r"`--checkpoint PATH \[--checkpoint-every SECONDS\]` \(default 60 s of wall time\) on (.*?), and `jd",
            "checkpoint",
        ),
    ):
        listed = re.search(pattern, (ROOT / "docs" / page).read_text(), re.S).group(1)
        have = {name for name, p in commands.items() if any(a.dest == dest for a in p._actions)}
        assert set(re.findall(r"`(\w+)`", listed)) == have, page


def benchmark_headers_missing(root: Path = ROOT) -> list[str]:
    """What the benchmark scripts' headers lack (benchmarks/README.md): every script in benchmarks/performance/,
    validation/ and design/ says in its module docstring the page that cites it ("Cited by"), its run time ("Run
    time") and, if it runs as a script, its command line with its own path."""
    missing = []
    for folder in ("performance", "validation", "design"):
        for path in sorted((root / "benchmarks" / folder).rglob("*.py")):
            text = path.read_text()
            doc = (ast.get_docstring(ast.parse(text)) or "").lower()
            rel = path.relative_to(root).as_posix()
            need = ["cited by", "run time"] + ([f"python {rel}"] if '__name__ == "__main__"' in text else [])
            missing += [f"{rel}: no {n!r}" for n in need if n not in doc]
    return missing


def test_every_benchmark_script_has_its_header():
    assert len(list((ROOT / "benchmarks").rglob("*.py"))) >= 40
    assert benchmark_headers_missing() == []


def test_the_header_check_fails_on_a_script_without_one(tmp_path):
    script = tmp_path / "benchmarks" / "validation" / "study.py"
    script.parent.mkdir(parents=True)
    main = 'if __name__ == "__main__":\n    pass\n'
    good = '"""A study.\n\n    python benchmarks/validation/study.py\n\nCited by: docs/x.md.\nRun time: 1 s.\n"""\n'
    script.write_text(good + main)
    assert benchmark_headers_missing(tmp_path) == []
    script.write_text(good.replace("python benchmarks/validation/study.py", ""))  # a module: no command needed
    assert benchmark_headers_missing(tmp_path) == []
    script.write_text('"""A study.\n\n    python benchmarks/study.py\n"""\n' + main)  # no page, no time, old path
    assert benchmark_headers_missing(tmp_path) == [
        "benchmarks/validation/study.py: no 'cited by'",
        "benchmarks/validation/study.py: no 'run time'",
        "benchmarks/validation/study.py: no 'python benchmarks/validation/study.py'",
    ]
