"""Every module's docstring examples run (doctest), so the examples in the docs stay true."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import rmc

MODULES = sorted(m.name for m in pkgutil.walk_packages(rmc.__path__, "rmc.")
                 if m.name != "rmc.__main__")


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0, f"{result.failed} doctest example(s) of {name} failed"
