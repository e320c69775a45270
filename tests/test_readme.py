"""The README's API example runs, so it cannot rot."""

import re
from pathlib import Path

import pytest

from hydroservo.caches import user_cache_dir

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], "README.md", "exec"), {})
    assert (tmp_path / "step.png").stat().st_size > 0


def test_readme_starts_with_the_two_commands_ci_runs():
    text = README.read_text()
    commands = re.findall(r"^    (python3 -m venv .*)$", text, flags=re.M)
    assert len(commands) >= 2 and "hydroservo report" in commands[0]
    ci = (README.parent / ".ci" / "run").read_text()
    assert commands[1] in ci


def readme_commands() -> list[str]:
    """The indented command lines of the README's "Command line" section."""
    text = README.read_text()
    section = text.split("## Command line", 1)[1].split("\n## ", 1)[0]
    return [line.strip().split("  #")[0].strip()
            for line in re.findall(r"^    (\.venv/bin/hydroservo .*)$", section, flags=re.M)]


@pytest.mark.slow  # a new shell per command
def test_readme_commands_run_as_written_in_a_fresh_shell(tmp_path):
    """Each command, literally, in a new shell with a bare environment, from a folder that
    looks like the repository (its .venv and examples/). The report command is the one
    CI runs (.ci/run) and tests/test_report.py builds; here its path check runs alone."""
    import subprocess

    root = README.parent
    (tmp_path / ".venv").symlink_to(root / ".venv")
    (tmp_path / "examples").symlink_to(root / "examples")
    commands = readme_commands()
    assert commands and not any(c.startswith("hydroservo ") for c in commands)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "MPLBACKEND": "Agg",
           "COLUMNS": "80"}
    # the user cache folder the suite's own runs fill (the compiled engine, the loop
    # matrices): a fresh HOME would compile the engine again, a minute and a half of the
    # suite for what the commands do not test
    env["XDG_CACHE_HOME"] = str(user_cache_dir().parent)
    for command in commands:
        if " report " in command + " ":
            continue
        done = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"{command}\n{done.stderr}"
    assert (tmp_path / "step.png").stat().st_size > 0
    assert (tmp_path / "map.parquet").stat().st_size > 0
    assert (tmp_path / "likelihood.png").stat().st_size > 0


def test_readme_example_parameter_file_is_shipped():
    assert "examples/my_servo.toml" in README.read_text()
    assert (README.parent / "examples" / "my_servo.toml").is_file()
    assert "../shared" not in README.read_text()
