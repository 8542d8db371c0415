"""The command line's help: every quantity's unit is stated."""

from strongarm.cli import main


def test_help_states_units(capsys):
    assert main(["solve", "--help"]) == 0
    out = capsys.readouterr().out
    for unit in ("rad", "rad/s", "N*m", "kg", " s"):
        assert unit in out
