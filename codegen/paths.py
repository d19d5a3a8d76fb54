"""Where the committed C is read from and where the export writes by default: the one rule, in a checkout and installed.

- **In a checkout** (the folder holding ``symbolic/``, ``codegen/`` and
  ``validation/`` also holds ``pyproject.toml`` and ``generated/``; this is the
  case for ``pip install -e .`` and for running from the repository root),
  the committed C is ``<checkout>/generated/`` and ``python -m codegen.export``
  writes there by default, so that regenerating updates what is committed.
- **Installed** (``pip install .`` or a wheel), the committed C ships as
  package data in ``codegen/generated/`` of site-packages (read-only: SIL, the
  C closed loop, PIL, fuzzing and the bench read it), and the export writes to
  ``./generated`` of the current folder by default, never into site-packages.

Every module that reads the committed C or exports by default imports these
names; none works the paths out on its own. The C sources of the validation
tools (``validation/*/csrc``) and the templates sit next to their modules
and ship as package data, found through their module's ``__file__``.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["SOURCE_ROOT", "CHECKOUT", "GENERATED", "DEFAULT_OUT"]

#: The folder holding the packages symbolic/, codegen/, validation/ (a checkout, or site-packages).
SOURCE_ROOT = Path(__file__).resolve().parent.parent


def _checkout(root: Path) -> Path | None:
    """``root`` if it is a checkout of the repository (pyproject.toml and generated/ beside the packages)."""
    return root if (root / "pyproject.toml").is_file() and (root / "generated").is_dir() else None


#: The repository checkout these modules are imported from, or None when installed.
CHECKOUT: Path | None = _checkout(SOURCE_ROOT)

#: The committed generated C (double, float32, API, Makefile) this code was exported with.
GENERATED: Path = CHECKOUT / "generated" if CHECKOUT else Path(__file__).resolve().parent / "generated"

#: Default ``--out`` of ``python -m codegen.export`` and ``python -m validation``: the checkout's
#: generated/, or ``generated`` relative to the current folder when installed.
DEFAULT_OUT: Path = GENERATED if CHECKOUT else Path("generated")
