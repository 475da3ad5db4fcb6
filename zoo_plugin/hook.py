"""
Import hook that registers ``option_critic`` with rl_zoo3 whenever rl_zoo3 is imported.

RL Zoo has no plugin mechanism: ``rl_zoo3.train`` builds its ``--algo`` choices from ``rl_zoo3.utils.ALGOS`` when it
starts, so the literal ``python -m rl_zoo3.train --algo option_critic`` only works if ``option_critic`` is in that
dict before. ``sb3_options_zoo.pth``, installed at the root of site-packages, imports this module at interpreter
start-up; it puts a finder at the front of ``sys.meta_path`` that does nothing for any module but three of
rl_zoo3's (``rl_zoo3.utils``, ``rl_zoo3.hyperparams_opt``, ``rl_zoo3.exp_manager``). For those, it lets the normal
finders find the module, lets the normal loader execute it, then calls :mod:`zoo_plugin.registration` on the
executed module. Nothing heavy is imported until rl_zoo3 itself is.

Guarantees: importing this module never raises, installing twice is a no-op, an interpreter without rl_zoo3 is
unaffected, and a failure to register only warns (rl_zoo3 keeps working without ``option_critic``).
Set ``SB3_OPTIONS_ZOO_HOOK=0`` to switch the hook off (``python -m zoo_plugin.train`` still works then).
"""

import os
import sys

TARGETS = frozenset({"rl_zoo3.utils", "rl_zoo3.hyperparams_opt", "rl_zoo3.exp_manager"})
ENV_VAR = "SB3_OPTIONS_ZOO_HOOK"
_MARKER = "_sb3_options_zoo_hook"


def _after_import(fullname, module):
    """Register with a freshly executed rl_zoo3 module; warn instead of raising."""
    try:
        from zoo_plugin.registration import patch_module

        patch_module(fullname, module)
    except Exception as exc:  # never break rl_zoo3 because of the plugin
        import warnings

        warnings.warn(
            f"sb3-options could not register option_critic with {fullname}: {exc!r}",
            RuntimeWarning,
            stacklevel=2,
        )


class _PatchingLoader:
    """Wraps the real loader of a target module: executes the module, then registers with it."""

    def __init__(self, loader, fullname):
        self._loader = loader
        self._fullname = fullname

    def create_module(self, spec):
        create_module = getattr(self._loader, "create_module", None)
        return None if create_module is None else create_module(spec)

    def exec_module(self, module):
        try:
            self._loader.exec_module(module)
        finally:
            # Leave the module looking as if this wrapper had never been there.
            if getattr(module, "__loader__", None) is self:
                module.__loader__ = self._loader
            spec = getattr(module, "__spec__", None)
            if spec is not None and spec.loader is self:
                spec.loader = self._loader
        _after_import(self._fullname, module)

    def __getattr__(self, name):
        # get_source, get_code, is_package, get_resource_reader, ...: those of the real loader
        if name in ("_loader", "_fullname"):
            raise AttributeError(name)
        return getattr(self._loader, name)


class ZooFinder:
    """``sys.meta_path`` finder that only answers for :data:`TARGETS`, by asking the other finders first."""

    _sb3_options_zoo_hook = True

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in TARGETS:
            return None
        for finder in list(sys.meta_path):
            if getattr(finder, _MARKER, False):
                continue
            find_spec = getattr(finder, "find_spec", None)
            if find_spec is None:
                continue
            spec = find_spec(fullname, path, target)
            if spec is not None:
                break
        else:
            return None
        try:
            if spec.loader is not None and hasattr(spec.loader, "exec_module"):
                spec.loader = _PatchingLoader(spec.loader, fullname)
        except Exception:
            pass
        return spec

    def invalidate_caches(self):
        pass


def is_installed():
    """Whether a :class:`ZooFinder` is in ``sys.meta_path``."""
    return any(getattr(finder, _MARKER, False) for finder in sys.meta_path)


def install():
    """
    Put the finder in front of ``sys.meta_path`` (once) and register with the target modules already imported.

    :return: whether the hook is installed (``False`` when switched off through ``SB3_OPTIONS_ZOO_HOOK=0``)
    """
    if os.environ.get(ENV_VAR, "1").strip().lower() in ("0", "false", "no", "off"):
        return False
    if not is_installed():
        sys.meta_path.insert(0, ZooFinder())
        for name in sorted(TARGETS):
            module = sys.modules.get(name)
            if module is not None:
                _after_import(name, module)
    return True


try:
    install()
except Exception:  # a .pth line that raises prints an error at every interpreter start
    pass
