"""The command's exit: its code, flushed output and exit handlers, without the teardown."""

from __future__ import annotations

import subprocess
import sys

import pytest

_MAIN = ("import atexit, sys, threading, time\n"
         "atexit.register(lambda: print('handler ran', flush=True))\n"
         "{before}\n"
         "sys.argv = ['hydroservo', *{args!r}]\n"
         "from hydroservo.cli import main\n"
         "main()\n"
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
