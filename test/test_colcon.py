"""The package in a colcon workspace: `colcon build`, then resolve each node as ros2run does.

ros2cli is not installable here, so this does what ``ros2 run space_docking NODE``
does: find the package prefix with ament_index_python and run
``<prefix>/lib/space_docking/NODE``.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NODES = ["plant_simulator", "apm_control1", "apm_control2", "bag_recorder"]
COLCON = Path(sys.executable).parent / "colcon"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    if not COLCON.exists():
        pytest.skip("colcon-common-extensions is not installed (pip install '.[test]')")
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "space_docking"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".venv", ".git", "build", "install", "log", "__pycache__", "*.egg-info", "demo_out",
        ".pytest_cache"))
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}:{env.get('PATH', '')}"
    proc = subprocess.run([str(COLCON), "build", "--base-paths", "src"], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return ws


def test_colcon_installs_nodes_where_ros2_run_looks(workspace):
    prefix = workspace / "install" / "space_docking"
    for node in NODES:
        exe = prefix / "lib" / "space_docking" / node
        assert exe.is_file() and os.access(exe, os.X_OK), exe
    share = prefix / "share" / "space_docking"
    assert (share / "package.xml").is_file()
    assert (share / "config" / "space_robot_control1.yaml").is_file()
    # the URDFs, the vendored arm with its licence and notice (package://space_docking/...)
    assert (share / "config" / "space_robot_planar.urdf").is_file()
    for name in ("panda.urdf", "LICENSE", "NOTICE"):
        assert (share / "config" / "robots" / "panda" / name).is_file(), name
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages"
            / "space_docking").is_file()


def test_ros2_run_resolution_starts_a_node(workspace, ros_env):
    prefix = workspace / "install" / "space_docking"
    env = dict(ros_env)
    env["AMENT_PREFIX_PATH"] = f"{prefix}:{sys.prefix}"
    # as ros2run: package prefix from the ament index, then lib/<package>/<executable>
    code = ("from ament_index_python.packages import get_package_prefix, "
            "get_package_share_directory as s; import os; p = get_package_prefix('space_docking');"
            "print(os.path.join(p, 'lib', 'space_docking', 'plant_simulator')); "
            "print(s('space_docking'))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    exe, share = Path(out[0]), Path(out[1])
    assert exe == prefix / "lib" / "space_docking" / "plant_simulator"
    # started with the installed params files and a bad value, it must answer at once
    bad = workspace / "bad.yaml"
    bad.write_text("/**/plant_simulator:\n  ros__parameters:\n    dt: -0.01\n")
    proc = subprocess.run([str(exe), "--ros-args", "-r", "__ns:=/space_robot",
                           "--params-file", str(share / "config" / "space_robot.yaml"),
                           "--params-file", str(share / "config" / "space_robot_control1.yaml"),
                           "--params-file", str(bad)],
                          env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert "parameter 'dt' = -0.01" in proc.stderr
    # the executable runs this venv's Python and the workspace's installed copy
    assert exe.read_text().splitlines()[0].startswith("#!")
    assert list((prefix / "lib").glob("python3*/site-packages/space_docking/cli.py"))


def test_package_uri_resolves_to_the_installed_share(workspace):
    """With the colcon install on AMENT_PREFIX_PATH (as after ``source install/setup.bash``),
    ``package://space_docking/...`` resolves to the installed share/ copy, not the source
    tree. Catches a resolver that only knows the source layout."""
    prefix = workspace / "install" / "space_docking"
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix))
    out = subprocess.run(
        [sys.executable, "-c", "from space_docking.models.urdf import resolve_urdf_path; "
         "print(resolve_urdf_path('package://space_docking/config/robots/panda/panda.urdf'))"],
        env=env, capture_output=True, text=True, timeout=60, check=True).stdout.strip()
    assert Path(out) == prefix / "share" / "space_docking" / "config" / "robots" / "panda" \
        / "panda.urdf"
