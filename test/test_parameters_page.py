"""docs/parameters.md is what ``space-docking params --markdown`` generates from the ParamSpecs.

Catches: a ParamSpec added, renamed or re-documented without regenerating the page (the page
would then describe parameters the nodes no longer declare); a node or model left out of the
page; RST literals (````x````) or a ``|`` in a description leaking into the Markdown.
"""
import re
from pathlib import Path

import pytest

from space_docking.cli import main
from space_docking.paramdoc import REGENERATE, markdown_text, page

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "parameters.md"


def test_committed_page_is_the_generated_one():
    assert PAGE.is_file(), f"docs/parameters.md is missing: run `{REGENERATE}`"
    committed, generated = PAGE.read_text(), page()
    if committed != generated:
        old, new = committed.splitlines(), generated.splitlines()
        first = next((i for i, (a, b) in enumerate(zip(old, new)) if a != b),
                     min(len(old), len(new)))
        pytest.fail(f"docs/parameters.md is out of date (first difference at line {first + 1}"
                    f"); regenerate it with `{REGENERATE}` from the repository root")


def test_cli_writes_the_page(tmp_path, capsys):
    out = tmp_path / "sub" / "parameters.md"
    assert main(["params", "--markdown", "--out", str(out)]) == 0
    assert out.read_text() == page()
    assert main(["params", "--markdown"]) == 0
    assert capsys.readouterr().out.endswith(page())


def _names_from_node_command(node, model, capsys):
    """The names the older per-node command (``params NODE``) prints: a second path."""
    assert main(["params", node, "--model", model]) == 0
    return re.findall(r"^\| `([^`]+)` \|", capsys.readouterr().out, flags=re.M)


@pytest.mark.parametrize("node,model", [
    ("plant_simulator", "space_robot"), ("plant_simulator", "elbow_2dof"),
    ("plant_simulator", "vgt_truss"), ("apm_control0", "space_robot"),
    ("apm_control1", "space_robot"), ("apm_control2", "vgt_truss"),
    ("pd_controller", "elbow_2dof"), ("pd_feedforward_controller", "elbow_2dof"),
    ("feedback_linearization_controller", "elbow_2dof"),
    ("sliding_mode_controller", "elbow_2dof"), ("ik_trajectory", "elbow_2dof")])
def test_every_parameter_of_every_node_is_on_the_page(node, model, capsys):
    """Each name ``params NODE --model MODEL`` lists is in the node's section or the model's."""
    text = page()
    sections = dict(re.findall(r"^## (.+?)\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S))
    node_rows = set(re.findall(r"^\| `([^`]+)` \|", sections[f"Node `{node}`"], flags=re.M))
    model_rows = set(re.findall(r"^\| `([^`]+)` \|", sections[f"Model `{model}`"], flags=re.M))
    model_rows |= {"model.name"}  # in "Choosing the model"
    names = _names_from_node_command(node, model, capsys)
    assert names, "params NODE printed no rows"
    missing = [n for n in names if n not in (model_rows if n.startswith("model.") else node_rows)]
    assert not missing, f"{node} ({model}): not on the page: {missing}"
    extra = node_rows - set(names)
    assert not extra, f"{node}: on the page but not declared: {sorted(extra)}"


def test_markdown_cells():
    """RST literals become code; a pipe cannot end the cell; no HTML tag can open."""
    assert markdown_text("the ``x`` law") == "the `x` law"
    assert markdown_text("``a|b`` or c|d") == r"`a\|b` or c\|d"
    assert markdown_text("M* and <b> but <= 0") == r"M\* and &lt;b> but <= 0"
    rows = [line for line in page().splitlines() if line.startswith("| ")]
    assert rows and not any("``" in line for line in rows)


def test_params_without_node_or_markdown_is_one_line(capsys):
    assert main(["params"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "NODE" in err and "--markdown" in err
