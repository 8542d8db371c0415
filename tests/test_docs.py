"""The manual: the README stays a short manual, the site (make docs) builds offline from
docs/ with an API reference from the docstrings, and the docstrings render without warnings."""

import re
import subprocess
import sys
import warnings

import pytest
from locations import ROOT


def test_api_reference_builds_without_warnings(tmp_path):
    pytest.importorskip("pdoc")
    import pdoc.render

    import strongarm as sa

    pdoc.render.configure(docformat="numpy")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc("strongarm", output_directory=tmp_path)
    assert not [str(w.message) for w in caught]
    page = (tmp_path / "strongarm.html").read_text()
    for name in sa.__all__:  # every public name has its entry
        if not name.startswith("__"):
            assert f'id="{name}"' in page, name


def test_the_readme_is_a_short_manual():
    text = (ROOT / "README.md").read_text()
    lines = text.splitlines()
    assert len(lines) <= 400
    # .ci/run and CI read these two commands
    assert lines[2:6] == [
        "```bash",
        "make demo   # set up .venv, then plan the paper's task T1 on the built-in RR arm "
        "-> t1.json, t1.png",
        "make test   # set up .venv, then run the test suite (what .ci/run runs)",
        "```"]
    # the pick-and-place in a cell is the second example, from a spec, MoveIt and Python
    heads = [h for h in re.findall(r"^## (.*)$", text, re.M) if h.startswith("Example")]
    assert heads[1].startswith("Example 2: a pick-and-place in a cluttered cell"), heads
    for sub in ("### From a spec file", "### From MoveIt files", "### From Python"):
        assert sub in text.split("## Example 2")[1].split("## Example 3")[0], sub
    assert text.count("<!-- MBM-RESULTS") == 1 and text.count("<!-- /MBM-RESULTS -->") == 1
    for link in re.findall(r"\]\((docs/[^)#]+)", text):  # the README's links into the manual
        assert (ROOT / link).is_file(), link


def test_the_site_builds_offline_with_every_public_name(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    import strongarm as sa

    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q",
                           "--site-dir", str(site)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    home = (site / "index.html").read_text()
    assert "Example 2: a pick-and-place in a cluttered cell" in home  # the README
    api = (site / "api.html").read_text()
    for name in sa.__all__:
        if not name.startswith("__"):
            assert f'id="strongarm.{name}"' in api, name
    assert "usage: strongarm solve" in (site / "commands" / "solve.html").read_text()
    for page in site.rglob("*.html"):  # nothing the pages load comes from the network
        html = page.read_text()
        assert not re.search(r'<(script|img)[^>]*src="https?://', html), page
        assert not re.search(r'<link[^>]*href="https?://', html), page
