"""The URDF plants' RK4 step compiled against Pinocchio (``native.cpp``), optional.

The Python steps (``UrdfModel.rk4_step``, ``Mta6Model.rk4_step``) spend most of their
time in Python between Pinocchio's calls: a 7-DOF free flyer's step was 11-16 x one
``pin.aba`` call where its four ``aba`` calls are 4 x. The compiled step does the same
stages with no Python between them (about 5 x ``aba``: ``space-docking bench``, section
numerics_3d); likewise the 3-D control law 2's task terms and null-space damping (15 x ->
5 x ``aba``). The Python code stays as the reference (``test/test_native.py`` checks one
against the other) and as the fallback wherever the module is not built.

- ``space-docking native build``: compile it (g++, the headers of the Pinocchio that
  Python imports, Eigen's headers from ``cmeel-eigen`` (the ``native`` extra) or
  ``/usr/include/eigen3``); ``make`` does it when it sets up ``.venv``. About 25 s.
- ``space-docking native status``: whether it is built and used, and why not.
- ``SPACE_DOCKING_NATIVE=0``: the Python steps even when it is built.
- Where: ``SPACE_DOCKING_NATIVE_DIR``, else ``<venv>/var/space_docking/native`` in a
  virtual environment, else ``~/.cache/space_docking/native``; one file per source,
  Pinocchio and Python version (``key()``), so an upgrade never loads a stale build.
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import shlex
import subprocess
import sys
import sysconfig
from pathlib import Path
from types import ModuleType
from typing import Any

SOURCE = Path(__file__).with_name("native.cpp")
MODULE = "_native"
ENV_OFF = "SPACE_DOCKING_NATIVE"
ENV_DIR = "SPACE_DOCKING_NATIVE_DIR"

_loaded: dict[str, Any] = {}


class NativeBuildError(RuntimeError):
    """The compiled step could not be built (the message says what was missing)."""


def enabled() -> bool:
    """False when ``SPACE_DOCKING_NATIVE=0`` (or ``off``/``false``/``no``)."""
    return os.environ.get(ENV_OFF, "1").strip().lower() not in ("0", "off", "false", "no")


def build_dir() -> Path:
    """Where builds are kept (module docstring)."""
    if os.environ.get(ENV_DIR):
        return Path(os.environ[ENV_DIR])
    if sys.prefix != sys.base_prefix:
        return Path(sys.prefix) / "var" / "space_docking" / "native"
    return Path.home() / ".cache" / "space_docking" / "native"


def _pinocchio_version() -> str:
    import pinocchio
    return str(pinocchio.__version__)


def key() -> str:
    """The build's identity: the source, Pinocchio's version, the interpreter."""
    h = hashlib.sha256(SOURCE.read_bytes())
    h.update(_pinocchio_version().encode())
    h.update(sys.version.encode())
    h.update(" ".join(_flags()).encode())
    return h.hexdigest()[:16]


def path() -> Path:
    """The compiled module's file for this :func:`key`."""
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    return build_dir() / key() / f"{MODULE}{suffix}"


def _flags() -> list[str]:
    return ["-O2", "-std=c++17", "-ffp-contract=off", "-fPIC", "-shared",
            "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
            "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS"]


def _prefix() -> Path:
    """The prefix Pinocchio's Python module was installed under (``include/``, ``lib/``):
    ``cmeel.prefix`` for the PyPI wheel ``pin``, ``/opt/ros/<distro>`` or ``/usr`` for a
    system install."""
    import pinocchio
    p = Path(pinocchio.__file__).resolve().parent
    for parent in p.parents:
        if (parent / "include" / "pinocchio").is_dir():
            return parent
    raise NativeBuildError(f"no include/pinocchio above {p}: Pinocchio's headers are needed "
                           "(the PyPI wheel 'pin' ships them)")


def _eigen(prefix: Path) -> Path:
    for cand in (prefix / "include" / "eigen3", Path("/usr/include/eigen3")):
        if (cand / "Eigen" / "Core").is_file():
            return cand
    raise NativeBuildError("no Eigen headers (Eigen/Core): install them with "
                           "pip install cmeel-eigen (the 'native' extra) or apt's libeigen3-dev")


def command(out: Path) -> list[str]:
    """The compiler's command line for ``out``."""
    import numpy
    prefix = _prefix()
    lib = prefix / "lib"
    py = f"boost_python{sys.version_info[0]}{sys.version_info[1]}"
    cxx = os.environ.get("CXX", "g++")
    return ([cxx] + _flags()
            + [f"-I{prefix / 'include'}", f"-I{_eigen(prefix)}",
               f"-I{sysconfig.get_paths()['include']}", f"-I{numpy.get_include()}",
               str(SOURCE), "-o", str(out), f"-L{lib}", "-lpinocchio_default", f"-l{py}",
               "-leigenpy", f"-Wl,-rpath,{lib}"])


def build(force: bool = False, echo=None) -> Path:
    """Compile the module (unless this :func:`key` is built and ``force`` is off); its
    path. :class:`NativeBuildError` with the compiler's last lines when it fails."""
    out = path()
    if out.is_file() and not force:
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + f".tmp{os.getpid()}")
    cmd = command(tmp)
    if echo is not None:
        echo(" ".join(shlex.quote(c) for c in cmd))
    try:
        res = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError as err:
        raise NativeBuildError(f"no C++ compiler ({cmd[0]}: {err.strerror}); set CXX or "
                               "install g++") from None
    if res.returncode != 0:
        tail = " | ".join((res.stderr or res.stdout).strip().splitlines()[-4:])
        tmp.unlink(missing_ok=True)
        raise NativeBuildError(f"{cmd[0]} failed (exit {res.returncode}): {tail}")
    os.replace(tmp, out)  # whole or not at all: a reader never sees half a file
    for old in out.parent.parent.glob(f"*/{MODULE}*"):  # builds of other sources, versions
        if old.parent != out.parent:
            old.unlink(missing_ok=True)
            try:
                old.parent.rmdir()
            except OSError:
                pass  # something else in it: left
    _loaded.clear()
    return out


def module() -> ModuleType | None:
    """The compiled module, or None (not built for this :func:`key`, switched off, or
    failing to load: :func:`status` says which)."""
    if "module" in _loaded:
        return _loaded["module"]
    mod, why = None, None
    if not enabled():
        why = f"{ENV_OFF}=0"
    else:
        try:
            p = path()
            if not p.is_file():
                why = f"not built ({p} missing): space-docking native build"
            else:
                loader = importlib.machinery.ExtensionFileLoader(MODULE, str(p))
                spec = importlib.util.spec_from_file_location(MODULE, p, loader=loader)
                mod = importlib.util.module_from_spec(spec)
                loader.exec_module(mod)
        except Exception as err:  # noqa: BLE001 - the Python step is the fallback
            mod, why = None, f"could not load: {err}"
    _loaded["module"], _loaded["why"] = mod, why
    return mod


def status() -> dict[str, Any]:
    """``{"used": bool, "path": str, "why": reason when not used}``."""
    mod = module()
    out: dict[str, Any] = {"used": mod is not None, "why": _loaded.get("why")}
    try:
        out["path"] = str(path())
    except Exception as err:  # noqa: BLE001
        out["path"] = f"unknown ({err})"
    return out
