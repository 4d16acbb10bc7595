"""A component's documentation, written once from its declarations (the slave class's ports,
description and default experiment; the component's host requirements) and its folder's
README (the equations, with the papers' numbers), in two forms: the Markdown page of the docs
site (docs/, Sphinx) and the FMU's own `documentation/index.html` (FMI 2.0 and 3.0 section
2.x: the documentation a tool shows its user), so a user of a third-party tool reads the same
ports, units, ranges, defaults and requirements without the repository."""

import html

from markdown_it import MarkdownIt

from seacosim import reference_results
from seacosim.components import COMPONENTS
from seacosim.port_tables import port_table, readme, slave_class, with_port_table

PLATFORMS = {2: "linux64", 3: "x86_64-linux"}


def _experiment(experiment):
    return (f"start {experiment.start_time:g} s, stop {experiment.stop_time:g} s, communication step "
            f"{experiment.step_size:g} s" + (f", tolerance {experiment.tolerance:g}" if experiment.tolerance else ""))


def page(name):
    """The component's page in Markdown: its README with the ports table made from the
    declarations, then the default experiment and what a host needs."""
    component, slave = COMPONENTS[name], slave_class(name)
    path = readme(name)
    text = path.read_text() if path.is_file() else f"# {name}\n"
    try:
        body = with_port_table(text, slave)
    except ValueError:  # a README without its table (yet): the table goes after its text
        body = f"{text.rstrip()}\n\n{port_table(slave)}"
    title, _, rest = body.partition("\n")
    lines = [title, "", f"*{slave.description}*", rest.rstrip(), "",
             "## Default experiment", "", _experiment(slave.default_experiment) + ".", "",
             "## What a host needs", "",
             "- FMI 2.0 or FMI 3.0 co-simulation (`seacosim build` makes one FMU of each version), for Linux x86-64: "
             f"the {PLATFORMS[2]} and {PLATFORMS[3]} binaries are seacosim's loader, the only platform built and tested.",
             "- Python 3.11 or newer with " + ", ".join(f"`{r}`" for r in component.requires) + ". A host that runs "
             "Python itself (fmpy, libcosimpy) lends the FMU its own interpreter and packages. Any other host (a C "
             "program, a tool without Python) makes the FMU load the libpython and use the interpreter recorded at "
             "build time in `resources/loader.txt`, paths of the build machine: on another machine set "
             "`SEACOSIM_LIBPYTHON` (a libpython3 shared library) and `SEACOSIM_PYTHON` (the interpreter whose "
             "packages to use), or build it with `seacosim build --self-contained`, which carries its interpreter "
             "and packages. `resources/requirements.txt` in the FMU says which kind it is.",
             "- Saving and restoring the FMU's state (get/set/serialize FMU state) is supported."]
    return "\n".join(lines) + "\n"


_STYLE = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.4}"
          "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;padding:2px 6px;text-align:left}"
          "code{background:#f3f3f3}")


def fmu_index_html(name, fmi, requirements):
    """documentation/index.html of the FMU `name` of FMI version `fmi`: the page, with the
    FMU's own resources/requirements.txt (what this build needs of its host)."""
    markdown = MarkdownIt("commonmark").enable("table")
    reference = reference_results.path(name)
    carried = f"<p>This FMU carries its reference result as <code>documentation/{reference.name}</code>.</p>\n" \
        if reference.is_file() else ""
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(name)} "
            f"(FMI {fmi}.0)</title><style>{_STYLE}</style></head><body>\n"
            f"<p>This file: the FMI {fmi}.0 build of {html.escape(name)}.</p>\n{markdown.render(page(name))}{carried}"
            f"<h2>This FMU's requirements.txt</h2>\n<pre>{html.escape(requirements)}</pre>\n</body></html>\n")
