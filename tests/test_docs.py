"""README and docs/ stay true: the two commands match CI, links resolve, named commands exist,
no pre-move module paths."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Module paths of validation/ before it was split by concern (issue 15); each now lives in a subpackage.
OLD_MODULES = (
    "plant",
    "simulate",
    "pil_error",
    "pil_harness",
    "pil_inputs",
    "sil",
    "build",
    "api",
    "metrics",
    "closed_loop",
    "references",
    "disturbances",
    "analysis",
    "plots",
    "sympy_peer",
    "compare",
    "sampling",
    "m4f",
)
OLD_PATH = re.compile(r"validation[./](?:csrc/|(?:%s)\b)" % "|".join(OLD_MODULES))


def _readme_commands() -> list[str]:
    block = (ROOT / "README.md").read_text().split("```sh\n", 1)[1].split("```", 1)[0]
    return block.strip().splitlines()


def test_readme_starts_with_the_two_commands_and_ci_runs_the_second_verbatim():
    text = (ROOT / "README.md").read_text()
    assert text.index("```sh\n") < text.index("\n## ")  # before any section
    install, tests = _readme_commands()
    assert install == "python -m pip install -e . && python -m validation"
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert tests in ci, f"README's test command {tests!r} is not a line of .ci/run"


def test_readme_has_the_more_section_listing_every_docs_page():
    more = (ROOT / "README.md").read_text().split("\n## More\n", 1)[1]
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert f"(docs/{page.name})" in more, page.name


def _slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_and_anchors_resolve(page):
    text = page.read_text()
    bad = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if "://" in target:
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(target)
        elif anchor and anchor not in {_slug(h) for h in re.findall(r"^#+ (.+)$", dest.read_text(), re.M)}:
            bad.append(target)
    assert not bad, f"{page.name}: broken links {bad}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_command_named_exists(page):
    modules = set(re.findall(r"python -m ((?:symbolic|codegen|validation)[\w.]*)", page.read_text()))
    missing = sorted(m for m in modules if importlib.util.find_spec(m) is None)
    assert not missing, f"{page.name} names commands that do not exist: {missing}"


def test_no_module_path_from_before_the_split():
    files = [
        p
        for top in ("symbolic", "codegen", "validation", "tests", "docs", ".ci")
        for p in (ROOT / top).rglob("*")
        if p.suffix in {".py", ".md", ".c", ".h", ".in", ""} and p.is_file() and "__pycache__" not in p.parts
    ]
    files += [ROOT / "README.md", ROOT / "pyproject.toml"]
    stale = [
        f"{p.relative_to(ROOT)}:{i}: {m.group(0)}"
        for p in files
        if p != Path(__file__).resolve()
        for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
        for m in OLD_PATH.finditer(line)
    ]
    assert not stale, "stale module paths (validation/ is host/, sim/, target/, bench/ now):\n" + "\n".join(stale)


def test_the_stale_path_rule_can_fail():
    assert OLD_PATH.search("see validation.sil.GENERATED") and OLD_PATH.search("validation/csrc/closed_loop.c")
    assert not OLD_PATH.search("validation.host.sil") and not OLD_PATH.search("validation/sim/csrc/closed_loop.c")
    assert not OLD_PATH.search("validation.reproduce") and not OLD_PATH.search("validation.pil")


def test_readme_stays_a_front_page():
    # Issue 26: README is a front page, <= 12 KB; the manual's pages hold the rest.
    size = len((ROOT / "README.md").read_bytes())
    assert size <= 12 * 1024, f"README.md is {size:,} bytes, more than 12 KB"
