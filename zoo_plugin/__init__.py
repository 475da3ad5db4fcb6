"""
RL Zoo integration of sb3-options: registers ``option_critic`` with rl_zoo3.

Two ways in, both ending in the same idempotent :func:`register`:

- the literal ``python -m rl_zoo3.train --algo option_critic ...``: the ``sb3_options_zoo.pth`` file installed at the
  root of site-packages imports :mod:`zoo_plugin.hook`, which registers ``option_critic`` as soon as rl_zoo3's own
  modules are imported (and costs next to nothing in interpreters that never import rl_zoo3);
- the wrappers ``python -m zoo_plugin.train ...`` / ``python -m zoo_plugin.enjoy ...``, which need no hook.

This module is imported at every interpreter start (through the hook): it must stay free of heavy imports.
"""

ALGO = "option_critic"
HYPERPARAMS_FILE = f"{ALGO}.yml"

__all__ = ["ALGO", "HYPERPARAMS_FILE", "hyperparams_path", "register"]


def hyperparams_path(name: str = HYPERPARAMS_FILE) -> str:
    """
    Path of a hyperparameter file shipped with sb3-options.

    A wheel installs it as ``zoo_plugin/hyperparams/<name>``; in a source checkout (and an editable install) it is
    ``hyperparams/<name>`` at the repository root. The first of the two that exists is returned, else the first.
    """
    import os

    package_dir = os.path.dirname(os.path.abspath(__file__))
    candidates = [
        os.path.join(package_dir, "hyperparams", name),
        os.path.join(os.path.dirname(package_dir), "hyperparams", name),
    ]
    return next((path for path in candidates if os.path.isfile(path)), candidates[0])


def register() -> None:
    """
    Register ``option_critic`` with rl_zoo3: ``ALGOS``, ``HYPERPARAMS_SAMPLER`` / ``HYPERPARAMS_CONVERTER``, the
    default hyperparameter file and friendlier errors. Imports rl_zoo3; safe to call any number of times.
    """
    from zoo_plugin.registration import register_all

    register_all()
