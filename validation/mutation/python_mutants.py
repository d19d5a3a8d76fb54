"""Python mutants of the law, its guards and the configuration defaults, enumerated by cosmic-ray.

cosmic-ray's own operators and its way of applying one (``use_mutation``:
mutate the file on disk, restore it afterwards); only the enumeration is
filtered: in ``symbolic/config.py`` only the field definitions of the three
sections (their defaults) are mutated, not the loader and the validation.
"""

from __future__ import annotations

import ast
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["PyMutant", "MUTATED_FILES", "python_mutants", "config_default_lines"]

MUTATED_FILES = ("symbolic/law.py", "symbolic/guards.py", "symbolic/config.py")
CONFIG_SECTIONS = ("VehicleParams", "Gains", "Options")


@dataclass(frozen=True)
class PyMutant:
    path: str  # relative to the project root
    operator: str
    occurrence: int
    line: int
    col: int
    operator_args: tuple = ()

    @property
    def label(self) -> str:
        return f"line {self.line}: {self.operator} #{self.occurrence}"


def config_default_lines(source: str) -> set[int]:
    """Lines of the field definitions (name: type = default) in the three config sections."""
    lines: set[int] = set()
    for node in ast.parse(source).body:
        if isinstance(node, ast.ClassDef) and node.name in CONFIG_SECTIONS:
            for stmt in node.body:
                if isinstance(stmt, ast.AnnAssign) and stmt.value is not None:
                    lines.update(range(stmt.lineno, stmt.end_lineno + 1))
    return lines


def python_mutants(root: Path) -> list[PyMutant]:
    """Every cosmic-ray mutant of MUTATED_FILES under ``root`` (config.py: defaults only)."""
    from cosmic_ray.commands.init import init
    from cosmic_ray.work_db import WorkDB

    out = []
    with tempfile.TemporaryDirectory() as tmp:
        db = WorkDB(Path(tmp) / "session.sqlite", WorkDB.Mode.create)
        try:
            init([root / p for p in MUTATED_FILES], db, {})
            items = list(db.work_items)
        finally:
            db.close()
    keep_config = config_default_lines((root / "symbolic/config.py").read_text())
    for item in items:
        for mut in item.mutations:
            rel = str(Path(mut.module_path).relative_to(root))
            line, col = mut.start_pos
            if rel == "symbolic/config.py" and line not in keep_config:
                continue
            out.append(
                PyMutant(rel, mut.operator_name, mut.occurrence, line, col, tuple(sorted(mut.operator_args.items())))
            )
    return sorted(out, key=lambda m: (m.path, m.line, m.col, m.operator, m.occurrence))
