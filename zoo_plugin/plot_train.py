"""
``python -m zoo_plugin.plot_train ... -o FILE``: rl_zoo3's ``plot_train`` written to an image file.

rl_zoo3 2.9.2's ``python -m rl_zoo3.plots.plot_train`` only calls ``plt.show()``: on a machine without a display it
exits 0 and leaves nothing. This wrapper takes the same arguments plus ``-o/--output`` (a file name whose extension
matplotlib knows: .png, .pdf, .svg) and saves the figure there instead of showing it.
"""

import argparse
import sys


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("-o", "--output", required=True, help="image file to write (e.g. train.png)")
    args, zoo_args = parser.parse_known_args(sys.argv[1:] if argv is None else argv)

    import matplotlib

    matplotlib.use("Agg")  # no window, whatever the machine has
    import importlib

    import matplotlib.pyplot as plt

    # the module itself: rl_zoo3.plots exports a function of the same name
    zoo_plot_train = importlib.import_module("rl_zoo3.plots.plot_train")

    def save(*_args, **_kwargs) -> None:
        plt.savefig(args.output)
        print(f"Saved {args.output}")

    sys.argv = ["plot_train", *zoo_args]
    show, plt.show = plt.show, save
    try:
        zoo_plot_train.plot_train()
    finally:
        plt.show = show


if __name__ == "__main__":
    main()
