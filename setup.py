"""The package list, found rather than typed: seacosim and every folder of the component
folders, which pyproject's package-dir installs as seacosim.fmus, seacosim.controllers and
seacosim.orchestration (a new component folder is installed with no other file changed). Data
folders (a shipped system, the FMU binary's C sources) are listed as namespace packages, as
setuptools asks of every folder whose files the wheel holds."""

from setuptools import Extension, find_namespace_packages, setup

FOLDERS = ("fmus", "controllers", "orchestration")
SKIP = ("__pycache__",)


def found(*patterns):
    return [package for package in find_namespace_packages(include=list(patterns))
            if not any(part in SKIP for part in package.split("."))]


# the FMI 2.0 and FMI 3.0 binaries of every FMU (binaries/linux64/, binaries/x86_64-linux/), in
# place of pythonfmu's and pythonfmu3's export libraries; plain shared libraries, not Python
# extensions: nothing imports them. Here, not in pyproject, whose ext-modules table setuptools
# still calls experimental (a warning at every install)
NATIVE = {"depends": ["seacosim/native/python_slave.h"], "libraries": ["dl", "pthread"]}
BINARIES = [Extension(f"seacosim._fmi{version}_python", [f"seacosim/native/fmi{version}_python.c"], **NATIVE)
            for version in (2, 3)]

setup(ext_modules=BINARIES,
      packages=[*found("seacosim", "seacosim.*"),
                *(f"seacosim.{package}" for package in
                  found(*(pattern for folder in FOLDERS for pattern in (folder, f"{folder}.*"))))])
