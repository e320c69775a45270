"""The compiled engine's cache folder follows the sources it was compiled from."""

import hydroservo


def test_cache_folder_is_named_by_version_and_source_digest(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    folder = hydroservo.numba_cache_dir().name
    version, digest = folder.removeprefix("numba-").rsplit("-", 1)
    assert version == hydroservo.__version__
    assert len(digest) == 12 and int(digest, 16) >= 0


def test_a_given_cache_folder_is_kept(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert hydroservo.numba_cache_dir() == tmp_path
