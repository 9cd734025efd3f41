"""The Sphinx site (docs/conf.py) builds with warnings as errors and holds the API and CLI references.

Needs the ``docs`` extra (``pip install ".[docs]"``); skipped without Sphinx.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("sphinx", reason="the docs extra is not installed (pip install '.[docs]')")
    for module in ("numpydoc", "pydata_sphinx_theme", "myst_parser"):
        pytest.importorskip(module, reason="the docs extra is not installed (pip install '.[docs]')")
    from sphinx.cmd.build import build_main

    out = tmp_path_factory.mktemp("site")
    code = build_main(["-W", "--keep-going", "-q", "-b", "html", "-d", str(out / ".doctrees"), str(DOCS), str(out)])
    assert code == 0, "sphinx-build -W failed (see the warnings above)"
    return out


def _text(path: Path) -> str:
    return re.sub(r"<[^>]+>", "", path.read_text(encoding="utf-8"))


def test_every_docs_page_is_in_the_site(site):
    pages = {path.stem for path in DOCS.glob("*.md")} - {"index"}
    assert pages and all((site / f"{page}.html").is_file() for page in pages)


def test_the_cli_reference_holds_every_command_with_its_units(site):
    import typer

    from dctsync.cli import app

    text = _text(site / "cli.html")
    for name in typer.main.get_command(app).commands:
        assert f"Usage: dctsync {name}" in text, name
    assert "Sleeve (output shaft) speed [rpm]" in text


def test_the_api_reference_documents_the_public_entries(site):
    text = _text(site / "api.html")
    for name in ("simulate_shift", "drag_at_synchroniser", "ShiftResult", "resample", "reference_transmission",
                 "force_for_speed_matching"):
        assert name in text, name
    assert "target_speed_rpm" in text


def test_the_site_shows_the_version_and_the_changelog(site):
    import dctsync

    index = (site / "index.html").read_text(encoding="utf-8")
    assert f"<h1>dctsync {dctsync.__version__}" in index
    assert f'<p class="title logo__title">dctsync {dctsync.__version__}</p>' in index  # the navbar, on every page
    changelog = _text(site / "changelog.html")
    assert f"[{dctsync.__version__}] - " in changelog and "Keep a Changelog" in changelog
