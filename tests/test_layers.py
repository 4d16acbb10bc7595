"""The package's layers, checked on every module's import statements (any depth, lazy ones
too): the base layer (seacosim/*.py) imports nothing above it, the components (fmus/,
controllers/) nothing of orchestration/ or the tools, orchestration/ nothing of the tools
(the CLI, the build, the ports tables); and every import is absolute, so readers and tools
follow it without pyproject's package-dir mapping."""

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TOOLS = ("seacosim.cli", "seacosim.entry", "seacosim.fmu_build", "seacosim.port_tables",
         "seacosim.component_docs")
LAYER = {"base": 0, "component": 1, "orchestration": 2, "tool": 3}


def module_name(path):
    parts = path.relative_to(REPO).with_suffix("").parts
    parts = parts[:-1] if parts[-1] == "__init__" else parts
    return ".".join(parts if parts[0] == "seacosim" else ("seacosim", *parts))


def layer(module):
    if module in TOOLS:
        return LAYER["tool"]
    part = module.split(".")[1] if "." in module else ""
    return LAYER["component"] if part in ("fmus", "controllers") else \
        LAYER["orchestration"] if part == "orchestration" else LAYER["base"]


MODULES = sorted(p for top in ("seacosim", "fmus", "controllers", "orchestration") for p in (REPO / top).rglob("*.py"))


def imports(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            yield node.lineno, node.level, node.module or ""
        elif isinstance(node, ast.Import):
            yield from ((node.lineno, 0, alias.name) for alias in node.names)


def test_every_module_is_checked():
    assert len(MODULES) > 80 and {module_name(p) for p in MODULES} >= {"seacosim.fmi_slave", "seacosim.cli",
                                                                         "seacosim.orchestration.master"}


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(REPO)))
def test_imports_are_absolute_and_go_no_higher_than_their_layer(path):
    own = layer(module_name(path))
    for line, level, target in imports(path):
        assert level == 0, f"{path.name}:{line}: a relative import"
        if target.split(".")[0] == "seacosim":
            assert layer(target) <= own, f"{path.name}:{line}: imports {target}, a layer above it"
