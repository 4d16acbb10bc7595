"""The package list, found rather than typed: seacosim and every package of the component
folders, which pyproject's package-dir installs as seacosim.fmus, seacosim.controllers and
seacosim.orchestration (a new component folder is installed with no other file changed)."""

from setuptools import find_packages, setup

FOLDERS = ("fmus", "controllers", "orchestration")

setup(packages=["seacosim", *(f"seacosim.{package}" for package in
                              find_packages(include=[pattern for folder in FOLDERS for pattern in (folder, f"{folder}.*")]))])
