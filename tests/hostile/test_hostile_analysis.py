"""Hostile input to ``strongarm analysis``: a directory that holds no analysis database, or
another program's database, or another configuration's run, is refused and left as it was."""

import sqlite3

import pytest
from hostile_helpers import _run

from strongarm.analysis.first import FirstConfig, _check_existing_limits
from strongarm.analysis.store import Store


@pytest.mark.parametrize("content", [b"\x00garbage\xff" * 300, b"just text\n" * 50])
def test_analysis_plot_refuses_non_databases_and_writes_nothing(content, capsys, tmp_path,
                                                                monkeypatch):
    (tmp_path / "analysis.sqlite").write_bytes(content)
    code, err = _run(["analysis", "plot", "."], capsys, tmp_path, monkeypatch)
    assert code == 2 and "analysis database" in err
    assert (tmp_path / "analysis.sqlite").read_bytes() == content


def test_analysis_plot_never_writes_into_a_foreign_database(capsys, tmp_path, monkeypatch):
    db = tmp_path / "analysis.sqlite"
    conn = sqlite3.connect(db)
    conn.execute("CREATE TABLE customers (id INTEGER, name TEXT)")
    conn.commit()
    conn.close()
    before = db.read_bytes()
    code, err = _run(["analysis", "plot", "."], capsys, tmp_path, monkeypatch)
    assert code == 2 and "not a strongarm analysis database" in err
    assert db.read_bytes() == before  # no tables added, journal mode unchanged
    code, err = _run(["analysis", "first", "--out", ".", "--tasks", "T1", "--splines", "2"],
                     capsys, tmp_path, monkeypatch)
    assert code == 2 and "not a strongarm analysis database" in err
    assert db.read_bytes() == before


def test_a_second_configuration_on_one_directory_is_refused(tmp_path):
    a = FirstConfig(tasks=("T1",), splines=(2,), starts=1, limits_pct=(50.0, 75.0))
    b = FirstConfig(tasks=("T1",), splines=(2,), starts=1, limits_pct=(40.0, 60.0))
    with Store(str(tmp_path)) as s1, Store(str(tmp_path)) as s2:  # two runs at once
        _check_existing_limits(s1, a)
        with pytest.raises(ValueError, match="holds \\(or is running\\) a first analysis at "
                                             "50% 75%"):
            _check_existing_limits(s2, b)
        _check_existing_limits(s2, a)  # the same configuration may join


def test_a_second_failure_cap_on_one_directory_is_refused(tmp_path):
    from strongarm.analysis.second import SecondConfig, claim_failure_cap

    with Store(str(tmp_path)) as s1, Store(str(tmp_path)) as s2:
        claim_failure_cap(s1, SecondConfig(tasks=("T1",), splines=(2,), starts=10))
        with pytest.raises(ValueError, match="stops a walk after 10 failed starts"):
            claim_failure_cap(s2, SecondConfig(tasks=("T1",), splines=(2,), starts=20))
