"""[vehicle] m11, m22, m33 (issue 25): the diagonal of the default vehicle exports the default controller.

Model (1) uses the masses only as m11, m22, m33, so a configuration giving them
directly must give the very C of generated/ (the default's export), the header's
listing of the configuration aside (it lists the fields the diagonal was split into).
"""

from __future__ import annotations

from codegen.export import export
from codegen.paths import GENERATED
from symbolic.config import load_config

LISTING = " *   vehicle."


def _code(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if not ln.startswith(LISTING)]


def test_the_default_diagonal_exports_generated_c(tmp_path):
    cfg_file = tmp_path / "diag.toml"
    cfg_file.write_text("[vehicle]\nm11 = 215.0\nm22 = 265.0\nm33 = 80.0\n")  # 185 + 30, 185 + 80, 50 + 30
    export(load_config(cfg_file), tmp_path / "c")
    names = sorted(p.relative_to(GENERATED) for p in GENERATED.rglob("*") if p.is_file())
    assert names == sorted(p.relative_to(tmp_path / "c") for p in (tmp_path / "c").rglob("*") if p.is_file())
    listed = 0
    for name in names:
        mine, theirs = (tmp_path / "c" / name).read_text(), (GENERATED / name).read_text()
        assert _code(mine) == _code(theirs), name
        listed += mine != theirs
    assert listed > 0, "the listing of m, Iz and the added masses should show the split"
