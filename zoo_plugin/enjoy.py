"""
``python -m zoo_plugin.enjoy ...``: rl_zoo3's own ``enjoy`` with ``option_critic`` registered first.

The same arguments as ``python -m rl_zoo3.enjoy``; this entry point needs no import hook (no ``.pth`` file). When the
environment's dependency is missing (MuJoCo, Box2D), the error names the sb3-options extra to install.
"""

import argparse
import sys

from zoo_plugin import register


def main() -> None:
    register()
    from gymnasium.error import DependencyNotInstalled
    from rl_zoo3.enjoy import enjoy

    from zoo_plugin.registration import missing_extra_hint

    try:
        enjoy()
    except DependencyNotInstalled as exc:
        parser = argparse.ArgumentParser(add_help=False)
        parser.add_argument("--env", default="CartPole-v1")
        hint = missing_extra_hint(parser.parse_known_args(sys.argv[1:])[0].env)
        if hint is None:
            raise
        raise DependencyNotInstalled(f"{exc}\n{hint}") from exc


if __name__ == "__main__":
    main()
