"""Shared settings of the Python package's tests: short episodes so each test runs in well under
a second of simulation."""

import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]

SHORT = dict(episode="half", half_secs=4.0)


@pytest.fixture
def short():
    return dict(SHORT)
