"""The docs site's generated pages, written into docs/_generated/ before Sphinx reads the
sources (conf.py calls `write`): one page per component from its declarations
(`seacosim.component_docs`, the text each FMU carries as documentation/index.html) with the
plot of its reference result, the CLI reference from the command's own parser, and the DCP
wire protocol's PDU tables from the codec."""

import argparse
import csv
import os
import re
from pathlib import Path

GENERATED = Path(__file__).with_name("_generated")


def _subcommands(parser):
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {choice.dest: choice.help for choice in action._choices_actions}
    return [(name, helps.get(name, ""), sub) for name, sub in action.choices.items()]


def cli_reference():
    """Markdown: `seacosim --help` and each subcommand's --help, as the parser prints them."""
    from seacosim.cli import build_parser

    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width: one width for the page
    parser = build_parser()
    parts = ["# CLI reference", "", "Generated from the parser of the `seacosim` command: what `--help` prints.", "",
             "```text", parser.format_help().rstrip(), "```", ""]
    for name, text, sub in _subcommands(parser):
        parts += [f"## seacosim {name}", "", f"{text[0].upper()}{text[1:]}." if text else "", "",
                  "```text", sub.format_help().rstrip(), "```", ""]
    return "\n".join(parts)


def _label(column, units):
    """A CSV column with the unit of the port it shows (a_port_lambda_0.05: a_port's)."""
    unit = next((u for port, u in units.items() if column == port or column.startswith(port + "_")), None)
    return f"{column} ({unit})" if unit else column


def reference_plot(name, csv_path, png, units):
    """The component's reference result (<Name>_ref.csv): each column against the first,
    labelled with its port's unit (`units`: {port: unit})."""
    from seacosim.orchestration.figures import plt, save

    with open(csv_path, newline="") as f:
        header, *rows = list(csv.reader(f))
    columns = list(zip(*[[float(v) for v in row] for row in rows]))
    count = len(header) - 1
    wide = min(count, 3)
    fig, axes = plt.subplots((count + wide - 1) // wide, wide, figsize=(3.3 * wide, 2.4 * ((count + wide - 1) // wide)),
                             squeeze=False, sharex=True, layout="constrained")
    for k, ax in enumerate(axes.flat):
        if k >= count:
            ax.set_visible(False)
            continue
        ax.plot(columns[0], columns[k + 1], lw=1.2)
        ax.set_title(_label(header[k + 1], units), fontsize=9)
        ax.grid(alpha=0.3)
        if k >= count - wide:
            ax.set_xlabel(_label(header[0], units))
    fig.suptitle(f"{name}: reference result ({csv_path.name})", fontsize=10)
    save(fig, png, dpi=90)


def component_pages():
    """{file name: Markdown} of every component's page, and its reference plot written."""
    import importlib

    from seacosim import reference_results
    from seacosim.component_docs import page
    from seacosim.components import COMPONENTS
    from seacosim.port_tables import slave_class

    pages = {}
    for name, component in COMPONENTS.items():
        text = page(name)
        model = f"{component.package}.model"
        reference = reference_results.path(name)
        if reference.is_file():
            units = {"time": "s", **{port.name: port.unit for port in slave_class(name).ports if port.unit}}
            reference_plot(name, reference, GENERATED / f"{name}_ref.png", units)
            text += f"\n## Reference result\n\n![{name}'s reference result]({name}_ref.png)\n"
        if importlib.util.find_spec(model) is not None:
            text += f"\n## Equations (`model.py`)\n\n```{{eval-rst}}\n.. automodule:: {model}\n   :members:\n```\n"
        pages[f"{name}.md"] = text
    return pages


def wire_protocol():
    """Markdown tables of every DCP PDU's fields with their byte offsets and types, and of the
    states, from the codec's own tables (orchestration/dcp.py)."""
    import struct

    from seacosim.orchestration.dcp import LAYOUTS, State

    types = {"B": "uint8", "H": "uint16", "I": "uint32", "Q": "uint64", "q": "int64", "16s": "uint8[16]"}
    rows = ["| type id | PDU | fields (byte offset: name type) | payload |", "|---|---|---|---|"]
    for pdu, (fmt, names, payload) in sorted(LAYOUTS.items()):
        codes, offset, fields = re.findall(r"\d*[a-zA-Z]", fmt[1:]), 0, []
        for code, name in zip(codes, names):
            fields.append(f"{offset}: {name} {types[code]}")
            offset += struct.calcsize("<" + code)
        rows.append(f"| 0x{pdu.value:02X} | {pdu.name} | {'; '.join(fields)} | {'follows' if payload else '-'} |")
    states = ["| state id | state |", "|---|---|"] + [f"| 0x{s.value:02X} | {s.name} |" for s in State]
    return "\n".join(rows + ["", "The slave's states (`state_id`):", ""] + states) + "\n"


def write():
    GENERATED.mkdir(exist_ok=True)
    files = {"cli-reference.md": cli_reference(), "wire-protocol.md": wire_protocol(), **component_pages()}
    for file, text in files.items():
        path = GENERATED / file
        if not path.is_file() or path.read_text() != text:  # unchanged files keep Sphinx's cache
            path.write_text(text)
