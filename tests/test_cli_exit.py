"""The command's exit: its code, flushed output and exit handlers, without the teardown."""

from __future__ import annotations

import subprocess
import sys

import pytest

#: Every test here runs the command in a new interpreter.
pytestmark = pytest.mark.slow

_MAIN = ("import atexit, sys, threading, time\n"
         "atexit.register(lambda: print('handler ran', flush=True))\n"
         "{before}\n"
         "sys.argv = ['hydroservo', *{args!r}]\n"
         "from hydroservo.cli import script\n"
         "script()\n"
         "print('not reached')\n")


def _main(args, before=""):
    return subprocess.run([sys.executable, "-c", _MAIN.format(args=args, before=before)],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(("args", "code"), [(["--version"], 0), (["run", "no-such"], 2)])
def test_the_exit_code_output_and_handlers_are_kept(args, code):
    got = _main(args)
    assert got.returncode == code, got.stderr
    assert got.stdout.rstrip().endswith("handler ran") and "not reached" not in got.stdout
    assert ("hydroservo" in got.stdout) if code == 0 else ("no-such" in got.stderr)


def test_a_process_with_another_thread_exits_the_usual_way():
    # Python's exit waits for the thread; the fast exit would have cut it off
    got = _main(["--version"], before="threading.Thread(target=lambda: (time.sleep(0.5), "
                                      "print('thread done', flush=True))).start()")
    assert got.returncode == 0 and "thread done" in got.stdout


def test_main_raises_systemexit_for_a_program_that_embeds_it():
    got = subprocess.run(
        [sys.executable, "-c", "import sys\nsys.argv = ['hydroservo', '--version']\n"
         "from hydroservo.cli import main\ntry:\n    main()\nexcept SystemExit as e:\n"
         "    print('caught', e.code)\nprint('still here')"],
        capture_output=True, text=True, timeout=120)
    assert got.returncode == 0 and "caught 0" in got.stdout and "still here" in got.stdout


def test_a_closed_stdout_is_no_traceback():
    got = subprocess.run([sys.executable, "-c", "import os, sys\nos.close(1)\nsys.stdout = None\n"
                          "sys.argv = ['hydroservo', '--version']\n"
                          "from hydroservo.cli import script\nscript()"],
                         capture_output=True, text=True, timeout=120)
    assert "Traceback" not in got.stderr, got.stderr


def test_a_profiler_gets_its_output(tmp_path):
    out = tmp_path / "run.prof"
    code = ("import sys\nsys.argv = ['hydroservo', '--version']\n"
            "from hydroservo.cli import script\nscript()")
    script_file = tmp_path / "entry.py"
    script_file.write_text(code)
    got = subprocess.run([sys.executable, "-m", "cProfile", "-o", str(out), str(script_file)],
                         capture_output=True, text=True, timeout=120)
    assert got.returncode == 0, got.stderr
    assert out.exists() and out.stat().st_size > 0
