"""
What users see of MuJoCo's warnings.

MuJoCo 4 warns that the ``settotalmass`` compiler attribute is deprecated each time gymnasium builds HalfCheetah from
its own XML asset: it goes to stderr and to a ``MUJOCO_LOG.TXT`` file in the working directory, once per env creation,
and there is nothing a user can do about it. Once ``sb3_options`` is imported, that one message is dropped and every
other MuJoCo warning becomes a Python ``RuntimeWarning`` (which ``warnings`` filters can control and which does not
write log files). Set ``SB3_OPTIONS_MUJOCO_WARNINGS=all`` to keep MuJoCo's own handling untouched.

MuJoCo is not imported for this: the handler is installed right after something else imports it.
"""

import importlib.abc
import importlib.util
import os
import sys
import warnings
from types import ModuleType
from typing import Any

#: Prefixes of MuJoCo warnings that come from the assets shipped by gymnasium and are not actionable by users
HARMLESS_WARNINGS = ("compiler attribute 'settotalmass' is deprecated",)


def mujoco_warning_handler(message: str) -> None:
    """
    Drop the known harmless warnings, re-emit the others as ``RuntimeWarning``.

    :param message: MuJoCo's warning text
    """
    if message.startswith(HARMLESS_WARNINGS):
        return
    warnings.warn(f"MuJoCo: {message}", RuntimeWarning, stacklevel=2)


def _install(mujoco: ModuleType) -> None:
    # Leave a handler that the user (or another library) installed alone.
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(mujoco_warning_handler)


class _MujocoImportHook(importlib.abc.MetaPathFinder):
    """One-shot finder: lets the normal machinery import ``mujoco``, then installs the handler."""

    def find_spec(self, fullname: str, path: Any, target: Any = None) -> Any:
        if fullname != "mujoco":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        original_exec_module = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            original_exec_module(module)
            try:
                _install(module)
            except Exception:  # never let a cosmetic hook break the import of mujoco
                pass

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def filter_mujoco_warnings() -> None:
    """Install the handler now if MuJoCo is loaded, else as soon as it is imported (idempotent)."""
    if os.environ.get("SB3_OPTIONS_MUJOCO_WARNINGS", "").lower() == "all":
        return
    if "mujoco" in sys.modules:
        module = sys.modules["mujoco"]
        if module is not None:  # None: the import is blocked on purpose
            _install(module)
    elif not any(isinstance(finder, _MujocoImportHook) for finder in sys.meta_path):
        sys.meta_path.insert(0, _MujocoImportHook())
