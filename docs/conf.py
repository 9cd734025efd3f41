"""Sphinx configuration of the dctsync site: the docs/ pages, the API reference and the CLI reference.

Build (warnings are errors): ``pip install ".[docs]" && sphinx-build -W -b html docs docs/_build/html``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import dctsync  # noqa: E402

project = "dctsync"
author = "dctsync developers"
copyright = "dctsync developers, BSD-3-Clause"
release = version = dctsync.__version__  # src/dctsync/_version.py, the one place that holds it

extensions = ["sphinx.ext.autodoc", "numpydoc", "myst_parser", "sphinx.ext.mathjax"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
html_theme = "pydata_sphinx_theme"
html_title = f"dctsync {release}"
html_static_path: list[str] = []

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc Parameters sections carry types and units
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()
myst_heading_anchors = 3
#: ``{{ release }}`` in a page is the version this site documents (the index page's title).
myst_enable_extensions = ["substitution"]
myst_substitutions = {"release": release}
# Unreferenced numpydoc citations (a References section the text does not cite by [n]) and a JSON
# example abbreviated with "…" are fine; everything else fails the build.
suppress_warnings = ["myst.header", "ref.citation", "misc.highlighting_failure"]
#: The docstrings write an absolute value as the physics texts do, ``|dw|``; reST would read it as a
#: substitution, so each such name (words, spaces, inner hyphens: ``|time-mean|``) stands for itself.
ABSOLUTE_VALUES = sorted({name for source in (Path(__file__).resolve().parents[1] / "src" / "dctsync").rglob("*.py")
                          for name in re.findall(r"(?<![|\w])\|([A-Za-z_](?:[\w ]|-(?=\w))*(?<=\w))\|(?![|\w])", source.read_text("utf-8"))})
rst_prolog = "\n".join(f".. |{name}| replace:: \\|{name}\\|" for name in ABSOLUTE_VALUES)


class CommandLineReference(Directive):
    """``.. dctsync-cli::``: the ``--help`` of every command, as typer prints it."""

    def run(self):
        import typer
        from typer.testing import CliRunner

        from dctsync.cli import app

        group = typer.main.get_command(app)
        runner = CliRunner()
        sections = []
        for name in [None, *sorted(group.commands)]:
            args = ["--help"] if name is None else [name, "--help"]
            text = runner.invoke(app, args, prog_name="dctsync", env={"COLUMNS": "100", "NO_COLOR": "1"}, terminal_width=100).output
            title = "dctsync" if name is None else f"dctsync {name}"
            section = nodes.section(ids=[nodes.make_id(title)])
            section += nodes.title(text=title)
            section += nodes.literal_block(text, text)
            sections.append(section)
        return sections


def setup(app):
    app.add_directive("dctsync-cli", CommandLineReference)
