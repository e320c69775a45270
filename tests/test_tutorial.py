"""docs/tutorial.md runs as written: its shell blocks in a bare shell, its Python blocks in
one namespace, from a folder that looks like the repository."""

import re
import subprocess
from pathlib import Path

import pytest

from hydroservo.caches import user_cache_dir

#: The tutorial's shell blocks run in new shells (and build a report).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"


def test_tutorial_shell_and_python_blocks_run(tmp_path, monkeypatch):
    text = TUTORIAL.read_text()
    (tmp_path / ".venv").symlink_to(ROOT / ".venv")
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "MPLBACKEND": "Agg",
           "COLUMNS": "80"}
    # the user cache folder the suite's own runs fill (the compiled engine, the loop
    # matrices): a fresh HOME would compile the engine again, a minute and a half of the
    # suite for what the commands do not test
    env["XDG_CACHE_HOME"] = str(user_cache_dir().parent)
    shell = re.findall(r"```bash\n(.*?)```", text, flags=re.S)
    assert shell
    for block in shell:
        done = subprocess.run(["bash", "-ec", block], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"{block}\n{done.stderr}"
    assert (tmp_path / "my-report" / "summary.json").is_file()
    assert (tmp_path / "fg.csv").is_file() and (tmp_path / "bode-1.png").is_file()
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in re.findall(r"```python\n(.*?)```", text, flags=re.S):
        exec(compile(block, str(TUTORIAL), "exec"), namespace)
    assert (tmp_path / "my-api-report" / "index.html").is_file()
