"""Documentation links: every relative link resolves, every anchor names a heading.

Scope: README.md, docs/**/*.md, the FMUs' own documentation (fmus/*/documentation/*) and the
comments of the airframe files (fmus/fuselage/airframes/*.toml).

Rules
- Markdown links `](target)` and HTML `href="target"` / `src="target"` that are relative must
  name an existing file or folder; `file.md#anchor` must name a heading of that file (GitHub
  slug); `#anchor` alone a heading of the same file. http(s): and mailto: are not checked.
- The FMU documentation folder is copied into the FMU at build time, so its links must stay
  inside that folder; repository documents are cited there as text ("docs/fuselage.md of the
  helicosim repository"). Such text citations, like those in airframe comments, must name an
  existing file relative to the repository root, and a section given as `docs/x.md ("Title")`
  must be a heading of that file.
- README.md has at most 220 lines; no documentation file contains a machine-specific path.
"""
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

MD_LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_LINK = re.compile(r"""\b(?:href|src)\s*=\s*["']([^"']+)["']""", re.I)
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
HTML_HEADING = re.compile(r"<h[1-6][^>]*>(.*?)</h[1-6]>", re.I | re.S)
HTML_ID = re.compile(r"""\b(?:id|name)\s*=\s*["']([^"']+)["']""", re.I)
# a repository document cited as text: docs/x.md, optionally followed by ("Section title")
DOC_CITE = re.compile(r"(?<![\w/.-])(docs/[\w./-]+?\.md)(?:#([\w-]+))?(?:\s*\(\"([^\"]+)\"\))?")
MACHINE_PATH = re.compile(r"/work/|/root/|/home/[a-z]|\.venv/bin/activate|/tmp/")
FENCE = re.compile(r"^ {0,3}(```|~~~)")


def doc_files():
    files = [REPO / "README.md"]
    files += sorted((REPO / "docs").rglob("*.md"))
    files += sorted(p for p in (REPO / "fmus").glob("*/documentation/**/*")
                    if p.suffix in (".md", ".html", ".htm"))
    return files


def airframe_files():
    return sorted((REPO / "fmus" / "fuselage" / "airframes").glob("*.toml"))


def rel(path):
    return path.relative_to(REPO).as_posix() if path.is_relative_to(REPO) else path.as_posix()


def github_slug(title):
    """GitHub's heading anchor: inline markup removed, lowercase, punctuation other than
    `-` and `_` dropped, spaces to `-`."""
    t = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", title)  # links -> their text
    t = re.sub(r"<[^>]+>", "", t)                          # inline html
    t = t.strip().lower()
    t = re.sub(r"[^\w\- ]", "", t)
    return t.replace(" ", "-")


def without_code(text):
    """Markdown text with fenced code blocks, indented code blocks and inline code removed
    (links inside code are examples, not links)."""
    out, fenced, indented = [], False, False
    for line in text.split("\n"):
        if FENCE.match(line):
            fenced = not fenced
            out.append("")
            continue
        blank = line.strip() == ""
        if not fenced and not blank:
            starts_code = line.startswith(("    ", "\t"))
            # an indented block starts after a blank line and ends at a non-indented line
            indented = starts_code and (indented or (out[-1] == "" if out else True))
        if fenced or (indented and not blank):
            out.append("")
            continue
        out.append(re.sub(r"`[^`\n]*`", "", line))
    return "\n".join(out)


def headings(path):
    """Anchors of a file: GitHub slugs of its headings (with -1, -2 for repeats) and
    html ids."""
    text = path.read_text(encoding="utf-8")
    titles = []
    if path.suffix == ".md":
        fenced = False
        for line in text.split("\n"):
            if FENCE.match(line):
                fenced = not fenced
                continue
            m = None if fenced else HEADING.match(line)
            if m:
                titles.append(m.group(2))
    else:
        titles = [re.sub(r"<[^>]+>", "", h) for h in HTML_HEADING.findall(text)]
    slugs, seen = set(), {}
    for title in titles:
        s = github_slug(title)
        n = seen.get(s, 0)
        slugs.add(s if n == 0 else f"{s}-{n}")
        seen[s] = n + 1
    slugs.update(HTML_ID.findall(text))
    return titles, slugs


def links(path):
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".md":
        body = without_code(text)
        found = MD_LINK.findall(body) + HTML_LINK.findall(body)
    else:
        found = HTML_LINK.findall(text)
    return [t for t in found if not re.match(r"(?i)(https?:|mailto:|ftp:)", t)]


def check_link(src, target):
    """Problems with one relative link `target` written in file `src` (empty: fine)."""
    target_path, _, anchor = target.partition("#")
    dest = src if target_path == "" else (src.parent / target_path).resolve()
    if not dest.exists():
        return [f"{rel(src)}: link {target!r}: {target_path} does not exist"]
    problems = []
    if src.is_relative_to(REPO / "fmus") and "documentation" in src.relative_to(REPO).parts[:3]:
        folder = src.parent
        while folder.name != "documentation":
            folder = folder.parent
        if not dest.is_relative_to(folder):
            problems.append(f"{rel(src)}: link {target!r} leaves the FMU documentation folder "
                            "(it is copied into the FMU); cite the repository path as text")
    if anchor and dest.is_file() and dest.suffix in (".md", ".html", ".htm"):
        if anchor not in headings(dest)[1]:
            problems.append(f"{rel(src)}: link {target!r}: no heading #{anchor} in {rel(dest)}")
    return problems


def check_citations(src, text, root=REPO):
    """Problems with repository documents cited as text (docs/x.md ("Title"))."""
    problems = []
    for doc, anchor, title in DOC_CITE.findall(text):
        dest = root / doc
        if not dest.is_file():
            problems.append(f"{rel(src)}: cites {doc}, which does not exist")
            continue
        titles, slugs = headings(dest)
        if anchor and anchor not in slugs:
            problems.append(f"{rel(src)}: cites {doc}#{anchor}: no such heading")
        if title and not any(t.replace("`", "").startswith(title) for t in titles):
            problems.append(f"{rel(src)}: cites {doc} (\"{title}\"): no such heading")
    return problems


def comments(path):
    """The comment text of a TOML file (whole-line and trailing comments; naive about '#'
    inside strings, which the airframe files do not have)."""
    out = []
    for line in path.read_text(encoding="utf-8").split("\n"):
        if "#" in line:
            out.append(line[line.index("#") + 1:])
    return "\n".join(out)


@pytest.mark.parametrize("path", doc_files(), ids=rel)
def test_relative_links_resolve(path):
    problems = []
    for target in links(path):
        problems += check_link(path, target)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", [p for p in doc_files() if "documentation" in p.parts],
                         ids=rel)
def test_fmu_documentation_cites_existing_repository_documents(path):
    problems = check_citations(path, path.read_text(encoding="utf-8"))
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", airframe_files(), ids=rel)
def test_airframe_comments_cite_existing_documents(path):
    text = comments(path)
    problems = check_citations(path, text)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", doc_files() + airframe_files(), ids=rel)
def test_no_machine_specific_paths(path):
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".toml":
        text = comments(path)
    bad = [f"{rel(path)}:{i}: {line.strip()}" for i, line in enumerate(text.split("\n"), 1)
           if MACHINE_PATH.search(line)]
    assert not bad, "machine-specific paths:\n" + "\n".join(bad)


def test_readme_is_short():
    n = len((REPO / "README.md").read_text(encoding="utf-8").splitlines())
    assert n <= 220, f"README.md has {n} lines (at most 220: the rest belongs in docs/)"


def test_readme_links_every_topic_file():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    targets = {t.partition("#")[0] for t in links(REPO / "README.md")}
    missing = [rel(p) for p in sorted((REPO / "docs").glob("*.md")) if rel(p) not in targets]
    assert not missing, f"README.md does not link {missing}"
    assert "pip install -e . && cosim run scenarios/hover.toml" in readme
    assert "bash .ci/run" in readme


def test_the_checker_catches_broken_links(tmp_path):
    """The helpers flag what they should (so a silent regex cannot pass everything)."""
    assert github_slug("Junction contract (for fuselage FMUs built elsewhere)") == \
        "junction-contract-for-fuselage-fmus-built-elsewhere"
    assert github_slug("`cosim modes AIRFRAME.toml`") == "cosim-modes-airframetoml"
    assert github_slug("Periodic solution (quasi-linearization, section 2.8)") == \
        "periodic-solution-quasi-linearization-section-28"
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A\n\n## Two words (here)\n\n## Two words (here)\n")
    src = tmp_path / "README.md"
    src.write_text("# R\n\n## Conventions\n")
    assert check_link(src, "fmi-interface.md")            # the old README's broken link
    assert check_link(src, "docs/a.md#no-such-section")
    assert not check_link(src, "docs/a.md#two-words-here")
    assert not check_link(src, "docs/a.md#two-words-here-1")  # GitHub numbers repeats
    assert not check_link(src, "#conventions")
    assert check_link(src, "#no-such-section")
    assert check_citations(src, "see docs/no-such-file.md", root=tmp_path)
    assert check_citations(src, 'see docs/a.md ("No such heading")', root=tmp_path)
    assert not check_citations(src, 'see docs/a.md ("Two words")', root=tmp_path)
    assert MACHINE_PATH.search(". /work/.venv/bin/activate && python -m pytest")
    md = tmp_path / "x.md"
    md.write_text("[a](b.md) `[c](d.md)` <a href=\"i.html\">i</a> [w](https://x.org)\n\n"
                  "    [e](f.md)\n\n```\n[g](h.md)\n```\n")
    assert links(md) == ["b.md", "i.html"]
