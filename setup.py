"""Packages of the distribution: every package under symbolic/, codegen/, validation/, plus the committed C.

generated/ is not a Python package; it ships as package data of ``codegen.generated``
(installed as codegen/generated/, where codegen/paths.py looks for it outside a
checkout). Everything else (metadata, dependencies, package data) is in pyproject.toml.
"""

from setuptools import find_namespace_packages, setup

setup(
    # Namespace packages, so that data folders (templates/, csrc/) are packages too, as setuptools wants.
    packages=find_namespace_packages(include=["symbolic*", "codegen*", "validation*"], exclude=["*__pycache__*"])
    + ["codegen.generated"],
    package_dir={"codegen.generated": "generated"},
)
