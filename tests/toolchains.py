"""Tools a test needs from the machine: skip where absent, but fail under CI, which must install them."""

from __future__ import annotations

import os
import shutil

import pytest

# Debian packages that provide each tool (what .ci/run installs).
PACKAGES = {
    "arm-none-eabi-gcc": "gcc-arm-none-eabi libnewlib-arm-none-eabi",
    "arm-none-eabi-nm": "gcc-arm-none-eabi (binutils-arm-none-eabi)",
    "qemu-system-arm": "qemu-system-arm",
    "valgrind": "valgrind",
    "make": "make",
    "gcc": "gcc",
    "cmake": "cmake",
    "frama-c": "frama-c-base",
    "clang": "clang libclang-rt-14-dev",
    "gcov": "gcc",
}


def require_tools(*tools: str) -> None:
    """Skip the calling test if a tool is missing; under CI=true, fail instead."""
    missing = [t for t in tools if shutil.which(t) is None]
    if not missing:
        return
    pkgs = " ".join(sorted({PACKAGES.get(t, t) for t in missing}))
    msg = f"missing {', '.join(missing)}: apt-get install {pkgs}"
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI must install the embedded toolchain: {msg}")
    pytest.skip(msg)
