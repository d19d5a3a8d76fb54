"""The package layers import one way: read from every module's import statements, not from a list kept by hand.

symbolic <- codegen <- symbolic.proof; codegen <- validation.host <- validation.sim <- validation.target <- validation.bench,
and the other validation subpackages sit where ``ALLOWED`` says. The main job
(``validation/__main__.py``) and the thin entry points at ``validation/*.py``
may import any subpackage.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: package -> the project packages its modules may import (besides itself).
ALLOWED: dict[str, set[str]] = {
    "symbolic": set(),
    "codegen": {"symbolic"},
    # The proof checks the law *and* the CasADi Functions the generator builds from it.
    "symbolic.proof": {"symbolic", "codegen"},
    "validation.host": {"symbolic", "codegen"},
    "validation.sim": {"symbolic", "codegen", "validation.host"},
    "validation.target": {"symbolic", "codegen", "validation.host", "validation.sim"},
    "validation.campaign": {"symbolic", "codegen", "validation.host", "validation.sim"},
    "validation.tune": {"symbolic", "codegen", "validation.host", "validation.sim", "validation.campaign"},
    "validation.formal": {"symbolic", "codegen", "validation.host"},
    "validation.fmu": {"symbolic", "codegen", "validation.host", "validation.sim"},
    # The forward-tracking experiment: the campaign's loop, draws and metrics over candidate controllers.
    "validation.forward": {"symbolic", "codegen", "validation.host", "validation.sim", "validation.campaign"},
    "validation.bench": {"symbolic", "codegen", "validation.host", "validation.sim", "validation.target",
                         "validation.campaign"},
}
TOP_LEVEL = ("symbolic", "codegen", "validation")


def package_of(module: str) -> str | None:
    """The layer a dotted module name belongs to (``validation.sim.plant`` -> ``validation.sim``)."""
    parts = module.split(".")
    if parts[0] not in TOP_LEVEL:
        return None
    if parts[0] == "validation":
        # validation/<name>.py (the main job, an entry point) is the top, validation/<name>/ a layer
        return ".".join(parts[:2]) if len(parts) > 1 and (ROOT / "validation" / parts[1]).is_dir() else "validation"
    if parts[:2] in (["symbolic", "proof"], ["symbolic", "prove"]):
        return "symbolic.proof"
    return parts[0]


def module_name(path: Path, root: Path = ROOT) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def imported_modules(path: Path, root: Path = ROOT) -> set[str]:
    """Every project module ``path`` imports, relative imports resolved, function-local imports included."""
    me = module_name(path, root)
    pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            # `from validation import sim` names a subpackage, not an attribute
            found.update(f"{mod}.{a.name}" for a in node.names)
    return {m for m in found if package_of(m) is not None}


def layered_modules() -> list[Path]:
    return sorted(p for top in TOP_LEVEL for p in (ROOT / top).rglob("*.py") if "__pycache__" not in p.parts)


def layer_violations(path: Path, root: Path = ROOT) -> set[str]:
    """The imports of ``path`` that reach above or beside its layer."""
    me = package_of(module_name(path, root))
    if me == "validation":  # the main job and the entry points stand on top of everything
        return set()
    if me not in ALLOWED:
        return {f"(package {me} has no place in ALLOWED)"}
    return {f"{mod} ({other})" for mod in imported_modules(path, root)
            if (other := package_of(mod)) not in (me, "validation") and other not in ALLOWED[me]}


@pytest.mark.parametrize("path", layered_modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_point_down_the_layers(path):
    bad = layer_violations(path)
    assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}, above or beside its layer"


def test_the_checker_sees_wrong_way_imports(tmp_path):
    """The rule can fail: sim importing target (absolute) and bench (relative, inside a function) is reported."""
    src = tmp_path / "validation" / "sim" / "x.py"
    src.parent.mkdir(parents=True)
    src.write_text("from validation.target.pil import run_pil\n\ndef f():\n    from ..bench import main\n")
    layers = {v.rpartition(" ")[2] for v in layer_violations(src, tmp_path)}
    assert layers == {"(validation.target)", "(validation.bench)"}
