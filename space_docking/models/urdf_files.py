"""URDF files: where ``package://space_docking/...`` resolves, and the checks made on the XML
before Pinocchio reads it (a ``<robot>`` root, 1-DOF movable joints only), so a bad file
ends with one line naming ``model.urdf`` instead of a parser's traceback."""
from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from space_docking.params import fail

PACKAGE = "space_docking"


def package_share_dirs(package: str = PACKAGE) -> list[Path]:
    """Where ``package://PACKAGE/...`` is looked up, in order: the ament index, the
    interpreter prefix's ``share/PACKAGE`` (a ``pip install .``), and for this package the
    source tree (an editable install, which installs no data files)."""
    out: list[Path] = []
    try:
        from ament_index_python.packages import get_package_share_directory
        out.append(Path(get_package_share_directory(package)))
    except Exception:  # noqa: BLE001 - ament index absent or package not indexed
        pass
    out.append(Path(sys.prefix) / "share" / package)
    if package == PACKAGE:
        out.append(Path(__file__).resolve().parents[2])
    return out


def resolve_urdf_path(uri: str, name: str = "model.urdf") -> Path:
    """The file of ``uri`` (a path or ``package://PKG/PATH``); ConfigError naming ``name``."""
    if uri.startswith("package://"):
        pkg, _, rel = uri[len("package://"):].partition("/")
        if not pkg or not rel:
            raise fail(name, uri, "package://PACKAGE/PATH or a file path")
        dirs = package_share_dirs(pkg)
        for d in dirs:
            if (d / rel).is_file():
                return d / rel
        raise fail(name, uri, "an existing file (looked in " + ", ".join(str(d) for d in dirs)
                   + ")")
    p = Path(os.path.expanduser(uri))
    if not p.is_file():
        raise fail(name, uri, "an existing URDF file")
    return p


def parse_urdf(path: Path, uri: str) -> ET.Element:
    """The URDF's XML root, checked to be a ``<robot>`` (so urdfdom never sees bad XML)."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as err:
        raise fail("model.urdf", uri, f"a URDF that parses ({err})") from None
    if root.tag != "robot":
        raise fail("model.urdf", uri, f"a URDF (<robot> root element, got <{root.tag}>)")
    return root


def movable_joints(root: ET.Element, uri: str) -> list[str]:
    """Names of the URDF's movable joints (document order); only 1-DOF kinds supported."""
    out = []
    for j in root.iter("joint"):
        kind = j.get("type")
        if kind == "fixed":
            continue
        if kind not in ("revolute", "prismatic"):
            raise fail("model.urdf", uri, f"revolute, prismatic or fixed joints only "
                       f"(joint {j.get('name')!r} is {kind})")
        out.append(j.get("name"))
    return out


__all__ = ["PACKAGE", "package_share_dirs", "resolve_urdf_path", "parse_urdf", "movable_joints"]
