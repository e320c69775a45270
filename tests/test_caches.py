"""Where hydroservo keeps what it computes once (hydroservo.caches)."""

import sys
from pathlib import Path

import pytest

from hydroservo.caches import MODEL_CACHE_ENV, model_cache_dir, user_cache_dir


def test_on_linux_the_cache_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert user_cache_dir() == tmp_path / "xdg" / "hydroservo"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert user_cache_dir() == tmp_path / ".cache" / "hydroservo"


def test_macos_and_windows_have_their_own_folders(monkeypatch, tmp_path):
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setattr(sys, "platform", "darwin")
    assert user_cache_dir() == tmp_path / "Library" / "Caches" / "hydroservo"
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setenv("LOCALAPPDATA", str(tmp_path / "local"))
    assert user_cache_dir() == tmp_path / "local" / "hydroservo"
    monkeypatch.delenv("LOCALAPPDATA")
    assert user_cache_dir() == Path.home() / "AppData" / "Local" / "hydroservo"


@pytest.mark.parametrize("word", ["off", "OFF", "0", "no", " false "])
def test_the_model_cache_is_turned_off_by_a_word(monkeypatch, word):
    monkeypatch.setenv(MODEL_CACHE_ENV, word)
    assert model_cache_dir() is None


def test_the_model_cache_is_a_given_folder_or_beside_the_engine(monkeypatch, tmp_path):
    monkeypatch.setenv(MODEL_CACHE_ENV, str(tmp_path / "models here"))
    assert model_cache_dir() == tmp_path / "models here"
    monkeypatch.setenv(MODEL_CACHE_ENV, "  ")
    assert model_cache_dir() == user_cache_dir() / "models"
    monkeypatch.delenv(MODEL_CACHE_ENV)
    assert model_cache_dir() == user_cache_dir() / "models"
