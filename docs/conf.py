"""Sphinx configuration of the sb3-options documentation (Markdown pages through MyST).

Build it strictly (a warning fails the build), as ``tests/test_docs.py`` and CI do::

    sphinx-build -W --keep-going -b html docs docs/_build/html
"""

import datetime
import importlib
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# The package is installed (editable) in the dev environment; the path makes a plain checkout work too.
sys.path.insert(0, str(ROOT))

import sb3_options  # noqa: E402

# -- Project information -----------------------------------------------------------------------------------------------

project = "sb3-options"
author = "sb3-options contributors"
copyright = f"2025-{datetime.date.today().year}, {author}"
release = sb3_options.__version__
version = release

# -- General configuration ---------------------------------------------------------------------------------------------

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
language = "en"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "README.md"]
# Unresolved references to third-party objects (torch, SB3, gymnasium) render as plain code rather than warn:
# the build has no network access for intersphinx.
nitpicky = False

myst_enable_extensions = ["amsmath", "colon_fence", "deflist", "dollarmath"]
myst_heading_anchors = 3

autodoc_typehints = "signature"
autodoc_member_order = "bysource"
autodoc_default_options = {"show-inheritance": True}
# Only our own members and docstrings are documented (no :inherited-members:, no docstrings inherited from SB3 or
# gymnasium): third-party docstrings never enter the strict build. learn / predict / save / load are SB3's.
autodoc_inherit_docstrings = False

# -- HTML output -------------------------------------------------------------------------------------------------------

html_theme = "furo"
html_title = f"sb3-options {release}"
html_static_path: list[str] = []

# -- Robustness hooks --------------------------------------------------------------------------------------------------

OPTIONAL_PAGES = {"zoo": "the RL Zoo page"}  # written alongside the rest; linked only where present


def _drop_missing_optional_pages(app, docname: str, source: list[str]) -> None:
    """Leave an absent optional page out of the toctree and turn the links to it into text, instead of warning."""
    for page, text in OPTIONAL_PAGES.items():
        if (DOCS / f"{page}.md").exists():
            continue
        if docname == root_doc:
            source[0] = "\n".join(line for line in source[0].split("\n") if line.strip() != page)
        source[0] = re.sub(r"\{doc\}`(?:\.\./)*" + page + "`", text, source[0])


def _resolve_public_alias(app, env, node, contnode):
    """
    Resolve ``sb3_options.OptionCritic`` (the public, re-exported name used in docstrings) to the place where the
    object is documented (``sb3_options.option_critic.option_critic.OptionCritic``).
    """
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    if not target.startswith("sb3_options."):
        return None
    module_name, _, name = target.rpartition(".")
    try:
        obj = getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError, ValueError):
        return None
    canonical = f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', '')}"
    if canonical in ("", target) or not canonical.startswith("sb3_options."):
        return None
    node["reftarget"] = canonical
    domain = env.get_domain("py")
    return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], canonical, node, contnode)


def setup(app):
    app.connect("source-read", _drop_missing_optional_pages)
    app.connect("missing-reference", _resolve_public_alias)
