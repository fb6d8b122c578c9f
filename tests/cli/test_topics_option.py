"""``--topics FILE`` of the bag commands: documented in --help, a bad file is one line and
exit 1 before anything runs, and batch passes it on (its subcommands take the commands'
options)."""
from __future__ import annotations

import pytest

from hoist_estimator.cli import main

COMMANDS = ("replay", "calibrate", "diagnose")


@pytest.mark.parametrize("command", COMMANDS)
def test_help_names_the_topic_map(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--topics FILE" in text and "inputs:" in text and "ros__parameters" in text


@pytest.mark.parametrize("command", COMMANDS)
def test_a_bad_topic_map_is_one_line_and_exit_1(command, tmp_path, capsys):
    bag = tmp_path / "not_read"          # the map is checked before the bag is read
    bad = tmp_path / "map.yaml"
    bad.write_text("inputs:\n  mru: {type: imu, heave: {type: sonar}}\n", encoding="utf-8")
    extra = ["--cranes", "ps"] if command != "calibrate" else []
    assert main([command, str(bag), "--topics", str(bad), *extra]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "inputs.mru.heave.type: 'sonar' is not one of" in err[0], err
    assert main([command, str(bag), "--topics", str(tmp_path / "none.yaml"), *extra]) == 1
    assert "none.yaml: no such file" in capsys.readouterr().err
