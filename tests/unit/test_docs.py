"""The README documents every command and every setting (it is the user's reference)."""

from __future__ import annotations

from pathlib import Path

from curation.cli import cli
from schemas import iter_settings

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")


def test_every_command_is_in_the_readme():
    missing = []
    for name, command in cli.commands.items():
        subcommands = getattr(command, "commands", None)
        names = [f"maction {name} {sub}" for sub in subcommands] if subcommands else [f"maction {name}"]
        missing += [n for n in names if n not in README]
    assert missing == []


def test_every_setting_is_in_the_configuration_reference():
    missing = [f"{s}.{k}" for s, k, _d, _h in iter_settings() if f"`{s}.{k}`" not in README]
    assert missing == []


def test_readme_gives_the_two_commands():
    assert "pip install . && maction demo" in README
    assert "bash .ci/run" in README
    ci = (Path(__file__).resolve().parents[2] / ".ci" / "run").read_text()
    assert "python -m pytest" in ci
