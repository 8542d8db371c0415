"""One output check (issue 39, files/outputs.py): every command checks its outputs before
any work with one function, and a write the file system refuses after the check passed
is bad input (exit 2) naming the option, with no partial file left -- not an internal
error (exit 3) with a saved traceback."""

from __future__ import annotations

import errno
import os
import re

import pytest

from strongarm.cli import main
from strongarm.errors import InputError
from strongarm.files import atomic
from strongarm.files.outputs import check_output, make_directory, writing

# as root, os.access says a directory of sysfs is writable; creating a file there is refused
SYSFS = "/sys/kernel"
ROOT_ON_SYSFS = (hasattr(os, "geteuid") and os.geteuid() == 0 and os.path.isdir(SYSFS)
                 and os.access(SYSFS, os.W_OK))


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    """A small trajectory result (the planar arm's task T1)."""
    out = tmp_path_factory.mktemp("r") / "r.json"
    assert main(["solve", "--task", "T1", "--limits", "50%", "75%", "--starts", "1",
                 "--jobs", "1", "--out", str(out)]) == 0
    return str(out)


# ---------------------------------------------------------------------- the check
def test_check_output_refuses_what_cannot_be_written(tmp_path):
    (tmp_path / "bag").mkdir()
    (tmp_path / "plain").write_text("x")
    cases = [
        (dict(path=str(tmp_path / "no" / "x.json")), r"--out: directory .* does not exist"),
        (dict(path=str(tmp_path / "bag")), r"--out: .*bag' is a directory; give a file name"),
        (dict(path=str(tmp_path / "x.txt"), suffixes=(".json",)),
         r"--out: file name must end with \.json, got"),
        (dict(path=str(tmp_path / "x.txt"), suffixes=(".csv",), noun="csv"),
         r"--out: a csv file name must end with \.csv"),
        (dict(path=str(tmp_path / ("n" * 300 + ".json"))),
         r"--out: the file name is 305 bytes long; the file system takes at most"),
        (dict(path=str(tmp_path / "bag"), kind="bag"), r"--out: .*bag' already exists"),
        (dict(path=str(tmp_path / "plain"), kind="directory"),
         r"--out: .*plain' exists and is not a directory"),
        (dict(path=str(tmp_path / "no" / "d"), kind="directory"),
         r"--out: parent directory .* does not exist"),
        (dict(path="", required=True), r"--out: no output path given"),
        (dict(path=None, required=True), r"--out: no output path given"),
    ]
    for kwargs, match in cases:
        with pytest.raises(InputError, match=match):
            check_output(label="--out", **kwargs)
    with pytest.raises(ValueError, match="kind must be one of"):
        check_output(str(tmp_path / "x.json"), "--out", kind="pipe")


def test_check_output_accepts_what_can_be_written(tmp_path):
    check_output(None, "--plot", (".png",))  # not asked for
    check_output(str(tmp_path / "x.json"), "--out", (".json",))
    check_output(str(tmp_path / "plain.JSON"), "--out", (".json",))  # any case
    check_output(str(tmp_path / "new-bag"), "--out", kind="bag")
    check_output(str(tmp_path), "--out", kind="directory")
    check_output(str(tmp_path / "made-later"), "--out", kind="directory")


@pytest.mark.skipif(os.access("/", os.W_OK) and hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root may write a read-only directory")
def test_a_read_only_directory_is_refused_before_the_work(tmp_path):
    d = tmp_path / "ro"
    d.mkdir(mode=0o500)
    with pytest.raises(InputError, match=r"--out: directory .* is not writable"):
        check_output(str(d / "x.json"), "--out", (".json",))


def test_writing_turns_the_file_systems_refusal_into_bad_input():
    with pytest.raises(InputError, match=r"^--csv: cannot write /x/c\.csv: No space left on "
                                         r"device$"):
        with writing("/x/c.csv", "--csv"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    with pytest.raises(KeyError):  # not a write's failure: left alone
        with writing("/x/c.csv", "--csv"):
            raise KeyError("k")


def test_make_directory_makes_it_once(tmp_path):
    d = tmp_path / "runs"
    make_directory(str(d), "--out")
    make_directory(str(d), "--out")  # there already: kept
    assert d.is_dir() and list(d.iterdir()) == []
    with pytest.raises(InputError, match=r"^--out: cannot write .*/no/runs: No such file"):
        make_directory(str(tmp_path / "no" / "runs"), "--out")


# ---------------------------------------------------------------------- the commands
def test_a_full_disk_on_the_write_is_exit_2_with_no_partial_file(result, tmp_path,
                                                                  monkeypatch, capsys):
    """The write's last step fails (as a full disk or a quota would): exit 2 naming the
    option, nothing left in the directory (the atomic writer removes its temporary)."""
    def full(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic.os, "replace", full)
    out = tmp_path / "e.csv"
    code = main(["export", result, "--rate", "100", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert f"--out: cannot write {out}: No space left on device" in err
    assert "internal error" not in err
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(not ROOT_ON_SYSFS, reason="needs root and /sys (os.access says yes)")
@pytest.mark.parametrize("argv, name", [
    (["view", "{r}", "--out", "{d}/v.html"], "v.html"),
    (["report", "{r}", "--out", "{d}/r.html"], "r.html"),
    (["export", "{r}", "--rate", "100", "--out", "{d}/e.csv"], "e.csv"),
    (["export", "{r}", "--rate", "100", "--out", "{d}/bag", "--format", "mcap"], "bag"),
    (["solve", "--task", "T1", "--limits", "50%", "75%", "--starts", "1", "--jobs", "1",
      "--out", "{d}/s.json"], "s.json"),
    (["analysis", "first", "--tasks", "T1", "--splines", "2", "--starts", "1", "--jobs", "1",
      "--out", "{d}/a"], "a"),
])
def test_root_writing_into_sysfs_is_exit_2_naming_the_option(result, argv, name, capsys):
    before = set(os.listdir(SYSFS))
    code = main([a.format(r=result, d=SYSFS) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    # sysfs refuses a new file with EACCES, a new directory (the bag's) with EPERM
    assert re.search(rf"--out: cannot write {SYSFS}/{name}: (Permission denied|Operation "
                     "not permitted)$", err.strip()), err
    assert "internal error" not in err
    assert set(os.listdir(SYSFS)) == before  # no partial file, no temporary
