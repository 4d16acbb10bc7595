"""The ports table of each component README, generated from the FMU's port declarations (the
one place they are written): `python -m seacosim.port_tables` rewrites the tables (a developer's
tool: the READMEs are tracked files); a test holds each README to its FMU."""

import importlib
import re
from pathlib import Path

from seacosim.components import COMPONENTS

HEADER = "| port | kind | unit | start | range | description |\n|---|---|---|---|---|---|\n"
_TABLE = re.compile(re.escape(HEADER) + r"(?:\|.*\|\n)*")


def _number(value, integer):
    return "" if value is None else str(int(value)) if integer else repr(float(value))


def port_table(slave_class):
    rows = []
    for port in slave_class.ports:
        kind = port.kind + (" (tunable)" if port.tunable else "") + \
            (f" (feedthrough: {', '.join(port.depends_on)})" if port.depends_on else "")
        start = "" if port.kind == "output" else repr(port.start) if port.text else \
            str(int(port.start)) if port.integer else f"{port.start:g}"
        bounds = "" if port.min is None and port.max is None else \
            f"[{_number(port.min, port.integer)}, {_number(port.max, port.integer)}]"
        unit = "-" if port.integer or not port.unit else port.unit  # FMI gives Integer variables no unit
        description = port.description.replace("|", r"\|")  # a bare | would end the table's cell
        rows.append(f"| `{port.name}` | {kind} | {unit} | {start} | {bounds} | {description} |\n")
    return HEADER + "".join(rows)


def slave_class(name):
    return getattr(importlib.import_module(f"seacosim.{COMPONENTS[name].module}"), name)


def readme(name):
    return Path(importlib.import_module(COMPONENTS[name].package).__file__).with_name("README.md")


def with_port_table(text, slave):
    """README text with its ports table made from `slave`'s declarations."""
    text, count = _TABLE.subn(lambda _: port_table(slave), text, count=1)
    if count != 1:
        raise ValueError(f"{slave.__name__}'s README has no ports table")
    return text


def rewrite(name):
    path = readme(name)
    path.write_text(with_port_table(path.read_text(), slave_class(name)))


if __name__ == "__main__":
    for component in COMPONENTS:
        rewrite(component)
        print(f"rewrote {readme(component)}")
