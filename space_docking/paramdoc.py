"""The parameters page (docs/parameters.md), generated from the ParamSpecs.

``space-docking params --markdown [--out FILE]`` prints (or writes) it: one table per
plant model (the ``model.*`` parameters every node that carries a model takes) and one per
node (its own parameters), each row name, type, default, unit, range and description, as
the nodes declare them. ``test/test_parameters_page.py`` fails when the committed page
differs from this output.
"""
from __future__ import annotations

import re
from typing import Any, Iterable

from space_docking.params import REQUIRED, ParamSpec

REGENERATE = "space-docking params --markdown --out docs/parameters.md"

_RST_LITERAL = re.compile(r"``(.+?)``")
_CODE_SPAN = re.compile(r"(`[^`]*`)")
_TAG_START = re.compile(r"<(?=[A-Za-z/!?])")  # what could open an HTML tag


def markdown_text(text: str) -> str:
    """``text`` (a description, reStructuredText-ish) as the content of one table cell.

    RST literals (````x````) become Markdown code (```x```); outside code, ``*``, ``|`` and a
    ``<`` before a letter are escaped so they cannot start emphasis, a new cell or an HTML tag.
    """
    text = " ".join(str(text).split())
    text = _RST_LITERAL.sub(lambda m: f"`{m.group(1)}`", text)
    out = []
    for part in _CODE_SPAN.split(text):
        if part.startswith("`") and part.endswith("`") and len(part) > 1:
            out.append(part.replace("|", "\\|"))
        else:
            part = part.replace("\\", "\\\\").replace("*", "\\*").replace("|", "\\|")
            out.append(_TAG_START.sub("&lt;", part))
    return "".join(out)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"' if value == "" else value
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return repr(value)


def default_text(spec: ParamSpec) -> str:
    """The default as a YAML value in code, or *required*."""
    if spec.default is REQUIRED:
        return "required"
    return f"`{_value(spec.default)}`"


def table(specs: Iterable[ParamSpec]) -> str:
    """A Markdown table of ``specs``: name, type, default, unit, range, description."""
    rows = ["| name | type | default | unit | range | description |",
            "|---|---|---|---|---|---|"]
    for sp in specs:
        rng = markdown_text(sp.range_text())
        rows.append(f"| `{sp.name}` | {sp.type} | {default_text(sp)} | "
                    f"{markdown_text(sp.unit)} | {rng} | {markdown_text(sp.description)} |")
    return "\n".join(rows)


def _own(specs: Iterable[ParamSpec]) -> list[ParamSpec]:
    return [s for s in specs if not s.name.startswith("model.")]


def sections() -> list[tuple[str, str, list[ParamSpec]]]:
    """``(title, text, specs)`` for every model and every node, in page order."""
    from space_docking.control import APM_LAWS, TRACKING_LAWS
    from space_docking.models import NAME_SPEC, REGISTRY, model_module, model_specs
    from space_docking.sim.config import controller_specs, plant_specs
    from space_docking.tracking_run import trajectory_specs

    out: list[tuple[str, str, list[ParamSpec]]] = [(
        "Choosing the model", "`model.name` picks the plant model of a node that carries one "
        "(the plant, the controllers, `ik_trajectory`); the `model.*` parameters of that "
        "model follow, one table per model.", [NAME_SPEC])]
    for name in REGISTRY:
        doc = (model_module(name).__doc__ or "").strip().split("\n\n")[0]
        text = markdown_text(" ".join(doc.split())) + f" Selected by `model.name: {name}`."
        out.append((f"Model `{name}`", text,
                    [s for s in model_specs(name) if s.name != NAME_SPEC.name]))
    out.append(("Node `plant_simulator`", "The plant: integrates the model, publishes its "
                "state, applies the commands. Takes the `model.*` parameters of its model "
                "(`model.name`) as well.", _own(plant_specs("space_robot"))))
    for law in APM_LAWS:
        out.append((f"Node `{law}`", "An APM docking controller. Takes the `model.*` "
                    "parameters of its own model as well (by default the plant's values).",
                    _own(controller_specs(law, "space_robot"))))
    for law in TRACKING_LAWS:
        out.append((f"Node `{law}`", "A tracking controller of the elbow arm: follows "
                    "`joint_trajectory`. Takes the `model.*` parameters of its own model as "
                    "well (`model_mismatch` says which part of them it uses).",
                    _own(controller_specs(law, "elbow_2dof"))))
    out.append(("Node `ik_trajectory`", "Plans the elbow arm's joint trajectory and publishes "
                "it. Takes the `model.*` parameters of the arm as well (link lengths, joint "
                "limits).", _own(trajectory_specs("elbow_2dof"))))
    return out


def page() -> str:
    """The whole page, as committed in docs/parameters.md."""
    secs = sections()
    lines = [
        "# Parameters",
        "",
        f"<!-- Generated from the ParamSpecs by `{REGENERATE}`; do not edit by hand. -->",
        "",
        "Every parameter of every node, as the node declares it (type, default, unit, range "
        "and description; `ros2 param describe` shows the same). Give values in a ROS 2 "
        "params file (`/**/NODE:` keys, see [nodes and topics](nodes-and-topics.md)) or on "
        "the command line with `--set NODE.PARAM=VALUE`. A parameter marked *required* has "
        "no default. Write doubles as `3.0`, not `3`. A bad value stops the node (or the "
        "command) with one line naming the parameter and what was expected.",
        "",
        "`space-docking params NODE [--model NAME]` prints one node's table in the terminal. "
        "`bag_recorder` declares its parameters directly (output, topics, metadata, "
        "chunk_size, flush_period), see [nodes and topics](nodes-and-topics.md).",
        "",
        "Regenerate this page after changing a ParamSpec:",
        "",
        "```sh",
        REGENERATE,
        "```",
        "",
    ]
    for title, _, _ in secs:
        anchor = re.sub(r"[^a-z0-9 _-]", "", title.lower()).replace(" ", "-")
        lines.append(f"- [{title}](#{anchor})")
    lines.append("")
    for title, text, specs in secs:
        lines += [f"## {title}", "", text, "", table(specs), ""]
    return "\n".join(lines)
