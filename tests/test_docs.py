"""The API reference (make docs) builds from the docstrings without warnings."""

import warnings

import pytest

pdoc = pytest.importorskip("pdoc")


def test_api_reference_builds_without_warnings(tmp_path):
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
