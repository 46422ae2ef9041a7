"""jumpnav navigate: bad input is refused before anything is simulated (exit 2, no files)."""

import textwrap

import pytest

from jumpnav.cli.main import main

GOOD = """
name: t
bounds: [0.0, 0.0, 4.0, 2.0]
start: [0.5, 1.0, 0.0]
goal: [3.5, 1.0]
obstacles:
  - box:
      center: [2.0, 1.0]
      size: [0.3, 0.3, 0.5]
"""


def write(tmp_path, text):
    p = tmp_path / "w.yaml"
    p.write_text(textwrap.dedent(text))
    return p


@pytest.mark.parametrize("text,msg", [
    ("bounds: [0, 0, 4, 2]\nstart: [0.5, 1.0, 0.0]\ngoal: [3.5, 1.0\n", "yaml"),
    (GOOD + "colour: red\n", "colour"),
    (GOOD.replace("goal: [3.5, 1.0]", "goal: [4.5, 1.0]"), "goal"),
    (GOOD.replace("goal: [3.5, 1.0]", "goal: [2.0, 1.0]"), "inside obstacle"),
    (GOOD.replace("start: [0.5, 1.0, 0.0]", "start: [1.9, 1.0, 0.0]"), "collision"),
])
def test_bad_input_exit_2_and_no_output(tmp_path, capsys, text, msg):
    out = tmp_path / "out"
    rc = main(["navigate", str(write(tmp_path, text)), "--out", str(out)])
    assert rc == 2
    assert msg.lower() in capsys.readouterr().err.lower()
    assert not out.exists()


@pytest.mark.parametrize("cmd", [["demo"], ["navigate", "w.yaml", "--out", "o"]])
def test_sensing_is_realistic_unless_perfect_sensing(cmd):
    from jumpnav.cli.main import build_parser

    parser = build_parser()
    assert parser.parse_args(cmd).perfect_sensing is False
    assert parser.parse_args(cmd + ["--perfect-sensing"]).perfect_sensing is True
