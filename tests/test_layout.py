"""The package layers import one way and no module imports itself back: read from every module's import statements.

Layers, bottom to top (``LAYERS``: each layer and the layers under it that it
builds on): symbolic <- symbolic.proof; symbolic <- codegen <- validation.host
<- validation.sim <- validation.target, .campaign, .formal, .fmu <- .tune,
.bench; validation.host <- .mutation. The main job (``validation/__main__.py``),
``uuv-dsmc``'s dispatcher and the thin entry points at ``validation/*.py``
stand on top of everything.
Every import counts, function-local ("lazy") ones included, and there is no
exception list: an import up or beside its layer fails, and so does any cycle
of imports between modules, inside one package too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: layer -> the layers below it that its modules may import (besides their own). Nothing here is an exception: the
#: table is the architecture, and test_the_layers_are_a_hierarchy checks that it is one.
LAYERS: dict[str, set[str]] = {
    "symbolic": set(),
    # the proof checks the law; a check of codegen's Function gets it from its caller (tests/codegen/test_anchor.py)
    "symbolic.proof": {"symbolic"},
    "codegen": {"symbolic"},
    "validation.host": {"symbolic", "codegen"},
    "validation.sim": {"symbolic", "codegen", "validation.host"},
    "validation.target": {"symbolic", "codegen", "validation.host", "validation.sim"},
    "validation.campaign": {"symbolic", "codegen", "validation.host", "validation.sim"},
    "validation.tune": {"symbolic", "codegen", "validation.host", "validation.sim", "validation.campaign"},
    "validation.formal": {"symbolic", "codegen", "validation.host"},
    "validation.fmu": {"symbolic", "codegen", "validation.host", "validation.sim"},
    # The forward-tracking experiment: the campaign's loop, draws and metrics over candidate controllers.
    "validation.forward": {"symbolic", "codegen", "validation.host", "validation.sim", "validation.campaign"},
    "validation.bench": {
        "symbolic",
        "codegen",
        "validation.host",
        "validation.sim",
        "validation.target",
        "validation.campaign",
    },
    # The mutation tool: mutants of symbolic/ and codegen's template, exported and built with validation.host.
    "validation.mutation": {"symbolic", "codegen", "validation.host"},
    # Issue 23's phase-1 evidence: its own closed loop, campaign draws, the M4F cost estimate.
    "validation.delay": {
        "symbolic",
        "codegen",
        "validation.host",
        "validation.sim",
        "validation.target",
        "validation.campaign",
    },
}
TOP = "validation"  # validation/*.py: the main job, the dispatcher, the entry points
TOP_LEVEL = ("symbolic", "codegen", "validation")


def package_of(module: str, root: Path = ROOT) -> str | None:
    """The layer a dotted module name belongs to (``validation.sim.plant`` -> ``validation.sim``)."""
    parts = module.split(".")
    if parts[0] not in TOP_LEVEL:
        return None
    if parts[0] == "validation":
        # validation/<name>.py (the main job, an entry point) is the top, validation/<name>/ a layer
        return ".".join(parts[:2]) if len(parts) > 1 and (root / "validation" / parts[1]).is_dir() else TOP
    if parts[:2] in (["symbolic", "proof"], ["symbolic", "prove"]):
        return "symbolic.proof"
    return parts[0]


def module_name(path: Path, root: Path = ROOT) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _is_module(name: str, root: Path) -> bool:
    base = root.joinpath(*name.split("."))
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def imported_modules(path: Path, root: Path = ROOT) -> set[str]:
    """Every project module ``path`` imports, relative imports resolved, function-local imports included.

    ``from pkg import name`` imports the module ``pkg.name`` where there is one, else (an attribute) ``pkg``'s
    ``__init__``; the parent packages Python imports on the way are not counted (every module has them).
    """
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
            subs = {f"{mod}.{a.name}" for a in node.names}
            modules = {s for s in subs if _is_module(s, root)}
            found |= modules
            if len(modules) < len(subs):  # some names are attributes of mod itself
                found.add(mod)
    return {m for m in found if package_of(m, root) is not None}


def layered_modules(root: Path = ROOT) -> list[Path]:
    return sorted(p for top in TOP_LEVEL for p in (root / top).rglob("*.py") if "__pycache__" not in p.parts)


def layer_violations(path: Path, root: Path = ROOT) -> set[str]:
    """The imports of ``path`` that reach above or beside its layer."""
    me = package_of(module_name(path, root), root)
    if me == TOP:
        return set()
    if me not in LAYERS:
        return {f"(package {me} has no place in LAYERS)"}
    return {
        f"{mod} ({other})"
        for mod in imported_modules(path, root)
        if (other := package_of(mod, root)) != me and other not in LAYERS[me]
    }


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """module -> the project modules it imports (names resolved to the module that defines them)."""
    paths = {module_name(p, root): p for p in layered_modules(root)}

    def defining(name: str) -> str | None:
        while name and name not in paths:
            name = name.rpartition(".")[0]
        return name or None

    return {m: {d for i in imported_modules(p, root) if (d := defining(i)) not in (None, m)} for m, p in paths.items()}


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (each holds a cycle), by Tarjan's algorithm."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


@pytest.mark.parametrize("path", layered_modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_point_down_the_layers(path):
    bad = layer_violations(path)
    assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}, above or beside its layer"


def test_no_import_cycles():
    cycles = import_cycles(import_graph())
    assert not cycles, "modules that import each other (directly or through others): " + "; ".join(
        " <-> ".join(c) for c in cycles
    )


def test_the_layers_are_a_hierarchy():
    """LAYERS itself has no cycle and names only layers it defines, so 'below' means something."""
    assert all(deps <= set(LAYERS) for deps in LAYERS.values())
    assert not import_cycles({k: set(v) for k, v in LAYERS.items()})
    assert not any(k in v for k, v in LAYERS.items())


def test_the_checker_sees_wrong_way_imports(tmp_path):
    """The rule can fail: sim importing target (absolute) and bench (relative, inside a function) is reported."""
    src = tmp_path / "validation" / "sim" / "x.py"
    src.parent.mkdir(parents=True)
    src.write_text("from validation.target.pil import run_pil\n\ndef f():\n    from ..bench import main\n")
    (tmp_path / "validation" / "target").mkdir()
    (tmp_path / "validation" / "bench").mkdir()
    layers = {v.rpartition(" ")[2] for v in layer_violations(src, tmp_path)}
    assert layers == {"(validation.target)", "(validation.bench)"}


def test_the_checker_sees_the_proof_importing_codegen(tmp_path):
    src = tmp_path / "symbolic" / "proof" / "x.py"
    src.parent.mkdir(parents=True)
    src.write_text("def f():\n    from codegen.functions import DIAG\n")
    assert layer_violations(src, tmp_path) == {"codegen.functions (codegen)"}


def test_the_checker_sees_a_cycle(tmp_path):
    """A cycle through a lazy import and a package __init__ is found; importing a sibling through ``from . import``
    is not one."""
    pkg = tmp_path / "codegen"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("from . import b\n\ndef f():\n    return b\n")
    (pkg / "b.py").write_text("def g():\n    from .c import h\n")
    (pkg / "c.py").write_text("from .a import f\n")
    (pkg / "d.py").write_text("from . import a\n")  # the __init__ imports a, d imports a: no cycle
    assert import_cycles(import_graph(tmp_path)) == [["codegen.a", "codegen.b", "codegen.c"]]
    (pkg / "e.py").write_text("from . import f\n")  # f is the __init__'s attribute: e -> codegen
    (pkg / "__init__.py").write_text("from .a import f\nfrom .e import *\n")
    assert ["codegen", "codegen.e"] in import_cycles(import_graph(tmp_path))
