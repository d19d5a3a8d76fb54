"""`codegen.fmu.build_fmu`: the zip laid out as FMI 2.0 asks, valid for fmpy, built warning-free, deterministic."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from codegen.compiler import strict_host_flags
from codegen.paths import GENERATED
from codegen.fmu import build_fmu
from codegen.fmu_model import UNITS
from symbolic.config import Config
from validation.fmu.checks import validate

pytestmark = pytest.mark.fmu


def _md(fmu: Path) -> ET.Element:
    with zipfile.ZipFile(fmu) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def test_the_zip_holds_description_sources_and_binary(fmu2_path):
    with zipfile.ZipFile(fmu2_path) as zf:
        names = set(zf.namelist())
    assert {"modelDescription.xml", "binaries/linux64/uuv_dsmc.so", "sources/fmi2_wrapper.c"} <= names
    listed = {f.get("name") for f in _md(fmu2_path).iter("File")}
    # FMI 2.0 sec. 2.1.9: SourceFiles lists the .c files to compile; every one of them is in sources/.
    assert listed == {"fmi2_wrapper.c", "uuv_dsmc.c", "uuv_dsmc_api.c"}
    assert {f"sources/{n}" for n in listed} <= names
    assert {"sources/uuv_dsmc.h", "sources/uuv_dsmc_api.h", "sources/uuv_dsmc_status.h"} <= names


def test_fmpy_validation_reports_nothing(fmu_path):
    assert validate(fmu_path) == []


def test_fmi3_zip_has_the_build_description_and_its_platform_folder(fmu3_path):
    with zipfile.ZipFile(fmu3_path) as zf:
        names = set(zf.namelist())
        build = ET.fromstring(zf.read("sources/buildDescription.xml"))
    assert "binaries/x86_64-linux/uuv_dsmc.so" in names and "sources/fmi3_wrapper.c" in names
    listed = {f.get("name") for f in build.iter("SourceFile")}
    assert listed == {"fmi3_wrapper.c", "uuv_dsmc.c", "uuv_dsmc_api.c"}
    assert {f"sources/{n}" for n in listed} <= names
    md = _md(fmu3_path)
    assert md.get("fmiVersion") == "3.0" and md.find("CoSimulation").get("canGetAndSetFMUState") == "true"
    refs = [int(v.get("valueReference")) for v in md.find("ModelVariables")]
    assert len(set(refs)) == len(refs)  # FMI 3: one value-reference space for all types


def test_embedded_controller_is_the_committed_generated_c(fmu2_path):
    with zipfile.ZipFile(fmu2_path) as zf:
        for name in ("uuv_dsmc.c", "uuv_dsmc.h", "uuv_dsmc_api.c", "uuv_dsmc_api.h", "uuv_dsmc_status.h"):
            assert zf.read(f"sources/{name}").decode() == (GENERATED / name).read_text(), name


def test_strict_flags_are_the_generated_makefiles():
    # Read from the committed Makefile, independently of the template parser under test.
    text = (GENERATED / "Makefile").read_text()
    warn = re.search(r"^WARN\s*=\s*(.*)$", text, flags=re.M).group(1).split()
    host = re.search(r"^HOST_FLAGS\s*=\s*\$\(WARN\)\s*(.*)$", text, flags=re.M).group(1).split()
    assert strict_host_flags() == tuple(warn + host)
    assert "-Werror" in warn and "-Wpedantic" in warn


def test_every_variable_is_described_and_every_unit_defined(fmu2_path):
    md = _md(fmu2_path)
    defined = {u.get("name") for u in md.iter("Unit")}
    assert defined <= set(UNITS)
    variables = list(md.iter("ScalarVariable"))
    for sv in variables:
        assert sv.get("description"), sv.get("name")
        typ = sv[0]
        if typ.get("unit") is not None:
            assert typ.get("unit") in defined, sv.get("name")
    by_name = {sv.get("name"): sv for sv in variables}
    inputs = [sv.get("name") for sv in variables if sv.get("causality") == "input"]
    assert inputs == ["x", "y", "psi", "u", "v", "r", "xd", "yd", "xd_dot", "yd_dot", "xd_ddot", "yd_ddot"]
    assert by_name["tau_u"][0].get("unit") == "N" and by_name["tau_r"][0].get("unit") == "N.m"
    assert by_name["psi"][0].get("unit") == "rad" and by_name["xd_ddot"][0].get("unit") == "m/s2"
    for name in ("status", "xe", "ye", "psi_e", "S1", "S2", "F1_hat", "F2_hat", "F3_hat"):
        assert by_name[name].get("causality") == "output", name
    assert by_name["state.ctrl.F1_hat"].get("causality") == "local"
    # the C API's domain as min/max (codegen/domain.py)
    assert by_name["r"][0].get("max") == "10.0" and by_name["x"][0].get("min") == "-10000000.0"


def test_the_baked_configuration_is_listed(fmu2_path, cfg):
    md = _md(fmu2_path)
    consts = {
        sv.get("name"): sv[0].get("start") for sv in md.iter("ScalarVariable") if sv.get("variability") == "constant"
    }
    for section in (cfg.vehicle, cfg.gains, cfg.options):
        for name, value, _, _ in section.describe():
            assert float(consts[f"config.{section._section}.{name}"]) == value
    assert consts["config.options.variant"] == "paper" and consts["config.options.guards"] == "true"
    assert "vehicle.m = 185.0 kg" in md.get("description")


def test_rebuilding_changes_nothing_but_the_binary(fmu2_path, cfg, tmp_path):
    again = build_fmu(cfg, tmp_path, "double").path
    with zipfile.ZipFile(fmu2_path) as a, zipfile.ZipFile(again) as b:
        for name in a.namelist():
            if not name.startswith("binaries/"):
                assert a.read(name) == b.read(name), name


@pytest.mark.parametrize("precision, variant", [("float32", "paper"), ("double", "corrected")])
def test_other_precision_and_configuration_build_and_validate(precision, variant, cfg, fmu2_path, tmp_path):
    other = Config().with_options(variant=variant)
    path = build_fmu(other, tmp_path, precision).path
    assert validate(path) == []
    md = _md(path)
    assert md.get("guid") != _md(fmu2_path).get("guid")
    consts = {sv.get("name"): sv[0].get("start") for sv in md.iter("ScalarVariable")}
    assert consts["precision"] == precision and consts["config.options.variant"] == variant
    with zipfile.ZipFile(path) as zf:
        prefix = "uuv_dsmc_f32" if precision == "float32" else "uuv_dsmc"
        assert f"sources/{prefix}_api.c" in zf.namelist()
