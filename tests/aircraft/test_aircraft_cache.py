"""The verified cache of parsed aircraft files: hits are exact, damage is never trusted."""

import json

import pytest

from spiralctl.aircraft import aircraft_file as aircraft, cache as aircraft_cache
from spiralctl.aircraft.aircraft_file import default_aircraft_path, parse_aircraft


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SPIRALCTL_CACHE_DIR", str(tmp_path))
    return tmp_path


def _text():
    return default_aircraft_path().read_text()


def test_hit_equals_a_fresh_parse(cache, monkeypatch):
    text = _text()
    fresh = parse_aircraft(text, "a.toml")  # miss: parsed and stored
    assert len(list(cache.glob("aircraft-*.json"))) == 1

    def boom(*a):
        raise AssertionError("parsed again")

    monkeypatch.setattr(aircraft, "_parse_aircraft", boom)
    hit = parse_aircraft(text, "a.toml")
    assert hit == fresh and dict(hit.aero) == dict(fresh.aero)
    assert dict(hit.notes) == dict(fresh.notes) and hit.param_vector().tolist() == \
        fresh.param_vector().tolist()


@pytest.mark.parametrize("damage", ["value", "key", "truncate", "garbage", "nan"])
def test_damaged_entry_is_parsed_again(cache, damage):
    text = _text()
    want = parse_aircraft(text, "a.toml")
    (entry,) = cache.glob("aircraft-*.json")
    doc = json.loads(entry.read_text())
    if damage == "value":
        doc["aircraft"]["m"] = 2000.0  # without fixing the digest
        entry.write_text(json.dumps(doc))
    elif damage == "key":
        doc["key"] = "0" * 64
        entry.write_text(json.dumps(doc))
    elif damage == "truncate":
        entry.write_text(entry.read_text()[:100])
    elif damage == "garbage":
        entry.write_bytes(b"\x00\xff" * 50)
    else:  # a forged entry with a matching digest but a non-finite value
        doc["aircraft"]["m"] = float("nan")
        doc["sha256"] = aircraft_cache._digest(doc["aircraft"])
        entry.write_text(json.dumps(doc))
    assert aircraft_cache.get(text) is None
    assert parse_aircraft(text, "a.toml") == want


def test_other_text_other_key(cache):
    text = _text()
    parse_aircraft(text, "a.toml")
    other = text.replace('m = "1000 kg"', 'm = "1100 kg"')
    assert aircraft_cache.get(other) is None
    assert parse_aircraft(other, "b.toml").m == 1100.0


def test_cache_off(tmp_path, monkeypatch):
    monkeypatch.setenv("SPIRALCTL_CACHE_DIR", "off")
    parse_aircraft(_text(), "a.toml")
    assert aircraft_cache.cache_dir() is None


def test_errors_are_not_cached(cache):
    from spiralctl.errors import AircraftFileError

    bad = _text().replace('m = "1000 kg"', 'm = "-1 kg"')
    for _ in range(2):
        with pytest.raises(AircraftFileError):
            parse_aircraft(bad, "bad.toml")
    assert len(list(cache.glob("aircraft-*.json"))) == 0
