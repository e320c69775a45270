"""The collector off while imports load, on again after; the exit without teardown falls
back to the usual exit where it must (the exit itself: tests/test_cli_exit.py)."""

from __future__ import annotations

import gc
import sys
import threading

import pytest

from hydroservo.interpreter import collections_off, exit_without_teardown, is_observed


def test_the_collector_is_off_inside_and_as_it_was_after():
    assert gc.isenabled()
    with collections_off():
        assert not gc.isenabled()
    assert gc.isenabled()
    gc.disable()
    try:
        with collections_off():
            assert not gc.isenabled()
        assert not gc.isenabled()  # off before: left off
    finally:
        gc.enable()


def test_the_collector_comes_back_after_an_error():
    with pytest.raises(ValueError), collections_off():
        raise ValueError("in the block")
    assert gc.isenabled()


def test_a_tracer_makes_the_process_observed():
    previous = sys.gettrace()
    sys.settrace(lambda *args: None)
    try:
        assert is_observed()
    finally:
        sys.settrace(previous)


@pytest.mark.parametrize("code", ["a message", 2.5])
def test_a_code_that_is_not_a_number_exits_the_usual_way(code):
    with pytest.raises(SystemExit) as done:
        exit_without_teardown(code)
    assert done.value.code == code


def test_a_process_with_another_thread_exits_the_usual_way():
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        with pytest.raises(SystemExit) as done:
            exit_without_teardown(3)
        assert done.value.code == 3
    finally:
        stop.set()
        other.join()
