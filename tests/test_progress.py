"""The one progress bar (hydroservo.progress)."""

import io
import types

from rich.progress import Progress

from hydroservo.progress import RateColumn, progress_bar, track


def _rate(speed, unit="exp"):
    return RateColumn(unit).render(types.SimpleNamespace(speed=speed)).plain


def test_the_rate_is_per_second_or_seconds_per_item_when_slower():
    assert _rate(None) == "? exp/s" and _rate(0.0) == "? exp/s"
    assert _rate(2.5) == "2.50 exp/s" and _rate(1.0) == "1.00 exp/s"
    assert _rate(0.25, "chunk") == "4.0 s/chunk"


def test_the_bar_is_on_stderr_and_can_draw_nothing():
    bar = progress_bar("case")
    assert isinstance(bar, Progress) and bar.console.stderr and not bar.disable
    assert progress_bar("case", enabled=False).disable
    assert any(isinstance(c, RateColumn) and c.unit == "case" for c in bar.columns)


def test_track_yields_every_item_in_order_and_draws_nothing_off_a_terminal(capsys):
    assert list(track(iter("abc"), "letters", 3)) == ["a", "b", "c"]
    assert capsys.readouterr().err == ""


def test_on_a_terminal_track_draws_its_bar_and_still_yields_every_item(monkeypatch):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    monkeypatch.setattr("sys.stderr", screen)
    assert list(track(range(4), "counting", 4, unit="n")) == [0, 1, 2, 3]
    assert "counting" in screen.getvalue()
