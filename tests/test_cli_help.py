"""Help screens of every command (docs/user_guide.md, Command line): examples at the end, each of them
parsed against its command (so an example cannot name a missing or misspelt option), defaults with
their unit, no ``<bool>`` placeholder on flags, the default track model named wherever --model is."""

from __future__ import annotations

import shlex

import pytest

from slabtrack.cli import _click_command, main
from slabtrack.cli.examples import EXAMPLES, walk

COMMANDS = [(path, cmd) for path, cmd in walk(_click_command()) if path]


def _help(capsys, path: str) -> str:
    code = main([*path.split(), "--help"])
    assert code == 0
    return capsys.readouterr().out


def _flat(text: str) -> str:
    """The help text without the box drawing, one space between words (wrapped cells rejoin)."""
    return " ".join(text.replace("│", " ").split())


@pytest.mark.parametrize("path", [p for p, _ in COMMANDS])
def test_every_command_has_examples_that_parse(path):
    assert EXAMPLES.get(path), f"no examples for {path}"
    root = _click_command()
    for line in EXAMPLES[path]:
        words = shlex.split(line)
        assert words[0] == "slabtrack"
        cmd, args, names = root, words[1:], []
        while hasattr(cmd, "commands") and args and args[0] in cmd.commands:
            names.append(args[0])
            cmd, args = cmd.commands[args[0]], args[1:]
        assert " ".join(names).startswith(path.split()[0])
        if hasattr(cmd, "commands"):
            continue
        ctx = cmd.make_context(" ".join(names), list(args))  # raises on an unknown option or a bad value
        assert ctx.params is not None


@pytest.mark.parametrize("path", ["check", "rc check", "simulate", "contact-study", "receptance", "axle-load-study",
                                  "cache list"])
def test_help_shows_examples_and_no_bool_placeholder(capsys, path):
    text = _help(capsys, path)
    assert "Examples:" in text and f"slabtrack {path}" in text
    assert "<bool>" not in text and "(default: ," not in text


@pytest.mark.parametrize("path", ["simulate", "contact-study", "receptance", "modes"])
def test_default_model_named_in_every_dynamic_help(capsys, path):
    text = _flat(_help(capsys, path))
    assert "default: simulation.model, 3d" in text
    # what the default costs, and the quick alternative in the text and in an example
    assert "GiB" in text and "--model 2d" in text
    assert any("--model 2d" in line for line in EXAMPLES[path])


def test_contact_study_help_counts_its_default_plan(capsys):
    """The plan the help announces is the product of the command's own defaults (realisations ×
    speeds × classes × panel states) and one modal basis per panel state."""
    import inspect

    from slabtrack.cli.dynamics_cmds import contact_study_cmd

    d = {k: p.default for k, p in inspect.signature(contact_study_cmd).parameters.items()}
    n = d["realisations"] * len(d["speeds"].split(",")) * len(d["classes"]) * len(d["panel_states"].split(","))
    n_states = len(d["panel_states"].split(","))
    text = _flat(_help(capsys, "contact-study"))
    assert f"= {n} passages and {n_states} modal bases (one per panel state)" in text


def test_defaults_carry_their_unit(capsys):
    text = _flat(_help(capsys, "check"))
    assert "default: static.load.axle_load, 17 t" in text and "default: design.t1, 0.19 m" in text
    text = _flat(_help(capsys, "receptance"))
    assert "default 10 Hz" in text and "default 1500 Hz" in text
    text = _flat(_help(capsys, "simulate"))
    assert "default: simulation.speed, 250 km/h" in text
