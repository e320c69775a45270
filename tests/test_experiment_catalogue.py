"""The experiment catalogue: written from the registry, read back the same; an entry found
by name, an unknown name refused with the known ones."""

from __future__ import annotations

import json

import pytest

from hydroservo.errors import SettingError
from hydroservo.experiment_catalogue import CATALOGUE_FILE, find_entry, read_catalogue
from hydroservo.experiments import get
from hydroservo.live_catalogue import (
    experiment_info,
    live_catalogue,
    setting_row,
    write_catalogue_file,
)


def test_the_catalogue_round_trips_through_its_file(tmp_path):
    path = write_catalogue_file(tmp_path / "experiments.json")
    assert path == tmp_path / "experiments.json"
    assert read_catalogue(path) == live_catalogue()
    # the committed file's layout: one space of indent, a newline at the end
    text = path.read_text(encoding="utf-8")
    assert text.endswith("}\n") and text.startswith('{\n "experiments": [')
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left


def test_an_entry_is_found_by_name():
    entries = read_catalogue()
    entry = find_entry(entries, "gross-step")
    assert entry["info"]["name"] == "gross-step"
    assert entry["info"] == json.loads(json.dumps(experiment_info(get("gross-step"))))
    assert [row[0] for row in entry["table"]] == [s.name for s in get("gross-step").settings]


def test_an_unknown_name_says_the_nearest_and_the_known_ones():
    entries = [{"info": {"name": "rig-collision"}}, {"info": {"name": "gross-step"}}]
    with pytest.raises(SettingError, match=r"^unknown experiment 'rig-colision'.*rig-collision"
                                           r".*\(known: rig-collision, gross-step\)$"):
        find_entry(entries, "rig-colision")
    with pytest.raises(SettingError, match=r"\(known: none registered\)$"):
        find_entry([], "gross-step")


def test_a_setting_row_holds_its_rule_fields():
    s = get("gross-step").settings[0]
    row = setting_row(s)
    assert list(row) == ["name", "default", "unit", "doc", "kind", "choices", "low", "high"]
    assert row["name"] == s.name and row["default"] == s.default


def test_the_default_file_is_the_packaged_one():
    assert CATALOGUE_FILE.name == "experiments.json" and CATALOGUE_FILE.parent.name == "data"
    assert CATALOGUE_FILE.is_file()
