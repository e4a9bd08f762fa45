"""The collector pause around large builds (core/gcpause.py) always gives the collector back."""

from __future__ import annotations

import gc

import pytest

from explainable_nav.core.gcpause import paused_gc
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.map import MapError


def test_the_pause_ends_when_the_build_fails_and_a_caller_s_own_pause_is_kept():
    assert gc.isenabled()
    with pytest.raises(ZeroDivisionError):
        with paused_gc():
            1 / 0
    assert gc.isenabled()
    gc.disable()
    try:
        with paused_gc():
            pass
        assert not gc.isenabled()  # the caller had turned it off: still off
    finally:
        gc.enable()


def test_a_map_load_leaves_the_collector_on_also_when_the_file_is_bad(tmp_path):
    load_map(find_config("maps/default_floor.yaml"))
    assert gc.isenabled()
    bad = tmp_path / "bad.yaml"
    bad.write_text("locations: 3\n")
    with pytest.raises(MapError, match="locations: expected a list"):
        load_map(bad)
    assert gc.isenabled()
