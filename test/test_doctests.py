"""The docstring examples are part of the documentation: run every module's doctests."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import explainable_nav

MODULES = sorted(m.name for m in pkgutil.walk_packages(explainable_nav.__path__, "explainable_nav."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_hold(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} fail"
