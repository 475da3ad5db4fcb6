"""
``python -m zoo_plugin.train ...``: rl_zoo3's own ``train`` with ``option_critic`` registered first.

The same arguments as ``python -m rl_zoo3.train``; this entry point needs no import hook (no ``.pth`` file).
"""

from zoo_plugin import register


def main() -> None:
    register()
    from rl_zoo3.train import train

    train()


if __name__ == "__main__":
    main()
