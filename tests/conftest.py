"""Fixtures shared by several test modules."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input import make_inputs


@pytest.fixture(scope="session")
def bad_inputs(tmp_path_factory) -> Path:
    """The bad-input tests' input files (`tests/bad_input.make_inputs`), made once."""
    return make_inputs(tmp_path_factory.mktemp("inputs"))
