"""The documentation site builds with no warning, and every command of its tutorials runs as
written: each ```console block's `$ ` lines, a page's blocks in one shell from an empty folder
(the checkout's examples/ beside it), must succeed, and each output line a block shows must
come out of it, in order (a line `...` stands for lines the page leaves out)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("*.md"))
_CONSOLE = re.compile(r"^```console\n(.*?)^```", re.M | re.S)


def console_blocks(page):
    """[(commands, shown output lines)] of each ```console block of `page`."""
    blocks = []
    for body in _CONSOLE.findall(page.read_text()):
        lines = body.splitlines()
        blocks.append(([line[2:] for line in lines if line.startswith("$ ")],
                       [line.strip() for line in lines if line.strip() and not line.startswith("$ ")]))
    return blocks


def test_the_three_uses_have_a_tutorial_each_with_commands():
    assert [page.stem for page in TUTORIALS] == ["fmpy-script", "hil-endpoint", "third-party-tool"]
    for page in TUTORIALS:
        assert sum(len(commands) for commands, _ in console_blocks(page)) >= 2, page.name


@pytest.mark.slow
def test_the_docs_build_with_no_warning(tmp_path):
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", "-d",
                           str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and not done.stderr.strip(), done.stderr[-3000:]
    html = (tmp_path / "html")
    for page in ("index", "_generated/MedusaPlant", "_generated/cli-reference", "tutorials/hil-endpoint", "api",
                 "guide/hil-dcp"):
        assert (html / f"{page}.html").is_file(), page
    assert "failed_thruster" in (html / "_generated" / "MedusaPlant.html").read_text()
    assert "seacosim hil" in (html / "_generated" / "cli-reference.html").read_text()
    assert "STC_do_step" in (html / "guide" / "hil-dcp.html").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("page", TUTORIALS, ids=lambda p: p.stem)
def test_every_command_of_the_tutorial_runs_as_written(page, tmp_path):
    (tmp_path / "examples").symlink_to(REPO / "examples")
    blocks = console_blocks(page)
    script = ["set -euo pipefail", "trap 'kill $(jobs -p) 2>/dev/null || true' EXIT"]
    for k, (commands, _) in enumerate(blocks):
        script += [f"echo '@@block {k}'"] + commands
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}", "COLUMNS": "120"}
    done = subprocess.run(["bash", "-c", "\n".join(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=1200)
    assert done.returncode == 0, f"{page.name}: exit {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    outputs = re.split(r"^@@block \d+\n", done.stdout, flags=re.M)[1:]
    assert len(outputs) == len(blocks)
    for (commands, shown), output in zip(blocks, outputs):
        position = 0
        for line in (line for line in shown if line != "..."):  # each shown line in order; ...: some left out
            found = output.find(line, position)
            assert found >= 0, f"{page.name}: {commands} did not print {line!r} (after what came before)\n{output}"
            position = found + len(line)
