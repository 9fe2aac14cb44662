"""The Hosek–Wilkie reference table in src/worldgen/render/hosek_wilkie_reference.h is what
Mitsuba 3's `sunsky` emitter gives today: regenerated here and compared number by number, so
the C++ test (hosek_wilkie_test.cpp, within 1 %) compares against Mitsuba, not against a
table that drifted."""
from __future__ import annotations

import pathlib
import re

import pytest

import sunsky_reference

ROOT = pathlib.Path(__file__).resolve().parents[2]


def numbers(text):
    return [float(x) for x in re.findall(r"(-?\d+\.?\d*(?:e-?\d+)?)f", text)]


@pytest.mark.slow
def test_reference_table_is_mitsubas():
    sky, sun = sunsky_reference.evaluate()
    table = (ROOT / "src/worldgen/render/hosek_wilkie_reference.h").read_text()
    expected = numbers(sunsky_reference.cpp_table(sky, sun, "x"))
    stored = numbers(table)
    assert len(stored) == len(expected) == 8 * len(sunsky_reference.CASES) + 5 * len(sunsky_reference.SUN_CASES)
    for a, b in zip(stored, expected):
        assert a == pytest.approx(b, rel=1e-5, abs=1e-12)
