"""codegen.precision and codegen.status: one vocabulary of precisions and names, one table of status bits.

Checked against what the export writes and what the committed C spells, so a
name built anywhere else, or a bit moved in the header but not in the table,
shows here.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from codegen import status
from codegen.paths import GENERATED as GEN
from codegen.precision import ANALYSIS_DIR, DOUBLE, FLOAT32, NAMES, PRECISIONS, STATUS_HEADER, by_name, by_prefix
from symbolic.guards import STATUS_FLAGS

pytestmark = pytest.mark.codegen


def test_names_and_prefixes():
    assert NAMES == ("double", "float32")
    assert (DOUBLE.prefix, FLOAT32.prefix) == ("uuv_dsmc", "uuv_dsmc_f32")
    assert FLOAT32.files == ("uuv_dsmc_f32.c", "uuv_dsmc_f32.h", "uuv_dsmc_f32_api.c", "uuv_dsmc_f32_api.h")
    assert FLOAT32.symbol("ctl_step") == "uuv_dsmc_f32_ctl_step" and FLOAT32.PREFIX == "UUV_DSMC_F32"
    assert DOUBLE.eva_driver == "analysis/uuv_dsmc_eva.c"
    assert (DOUBLE.literal(0.5), FLOAT32.literal(0.5)) == ("0.5", "0.5f")
    for p in PRECISIONS:
        assert by_name(p.name) is p and by_prefix(p.prefix) is p
    with pytest.raises(ValueError, match="precision 'half': one of double, float32"):
        by_name("half")
    with pytest.raises(ValueError, match="C prefix 'uuv'"):
        by_prefix("uuv")


def test_the_committed_folder_holds_exactly_the_names_built_here():
    files = {p.relative_to(GEN).as_posix() for p in GEN.rglob("*") if p.is_file()}
    named = {n for p in PRECISIONS for n in (*p.files, p.eva_driver)} | {STATUS_HEADER, "Makefile", "example_main.c"}
    assert files == named
    assert {Path(p.eva_driver).parent.as_posix() for p in PRECISIONS} == {ANALYSIS_DIR}
    for p in PRECISIONS:  # the C real type each file is emitted in
        assert f"typedef {p.real} {p.prefix}_real;" in (GEN / p.api_header).read_text()
        assert f"#define casadi_real {p.real}" in (GEN / p.source).read_text()


def test_status_table_is_the_header():
    header = (GEN / STATUS_HEADER).read_text()
    defined = dict(re.findall(r"^#define UUV_DSMC_(\w+) +\(1u << (\d+)\)", header, re.M))
    assert {n: int(b) for n, b in defined.items()} == {b.name: b.bit for b in status.STATUS_BITS}
    assert sorted(b.bit for b in status.STATUS_BITS) == list(range(len(status.STATUS_BITS)))  # no gap, no overlap
    assert [b.flag for b in status.CONDITIONS] == list(STATUS_FLAGS)
    assert status.ERROR_MASK == 0b11 and status.ALL_BITS == 0x3F
    assert "#define UUV_DSMC_ERROR_MASK     (UUV_DSMC_ERR_INPUT | UUV_DSMC_ERR_NUMERIC)" in header


@pytest.mark.parametrize("p", PRECISIONS, ids=lambda p: p.name)
def test_api_maps_each_flag_to_its_bit(p):
    code = (GEN / p.api_source).read_text()
    mapped = re.findall(rf"if \(flags\[(\d)\] != 0\.0{p.suffix}\) status \|= UUV_DSMC_(\w+);", code)
    assert [(int(i), n) for i, n in mapped] == [(i, status.bit_of_flag(f).name) for i, f in enumerate(STATUS_FLAGS)]
    eva = (GEN / p.eva_driver).read_text()
    assert "(ret & ~0x3Fu) == 0" in eva and "(ret & 0x1u) != 0" in eva  # the table's masks in the proof
