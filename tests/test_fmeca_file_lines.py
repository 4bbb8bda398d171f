"""FMECA chart files: every error names the file, the line, the row and the field (the line of
the field in its row, or in the row's joint override)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import faultarm
from faultarm.errors import FMECAError
from faultarm.fmeca.chart import FMECAChart

CHART = (Path(faultarm.__file__).parent / "models" / "fmeca.toml").read_text()


def _line_of_text(text: str, start: int) -> int:
    return text[:start].count("\n") + 1


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("severity = 6", "severity = 11", "severity"),
        ("rate_fit = 200", 'rate_fit = "x"', "rate_fit"),
        ("dangerous = true", 'dangerous = "yes"', "dangerous"),
        ("offset = [0.005, 0.02]", "offset = [0.005, 0.005]", "parameters.offset"),
        ('residual = "observer_bank"', 'residual = "gremlin"', "residual"),
        ("n_joints = 5", "n_joints = 0", "n_joints"),
    ],
)
def test_a_bad_field_names_file_and_line(old, new, field):
    assert old in CHART
    text = CHART.replace(old, new, 1)
    with pytest.raises(FMECAError) as e:
        FMECAChart.from_toml(text, "chart.toml")
    msg = str(e.value)
    line = _line_of_text(text, text.index(new))
    assert "\n" not in msg
    assert msg.startswith(f"chart.toml: line {line}: "), msg
    assert f"{field}: " in msg


def test_a_bad_override_names_the_override_line():
    starts = [m.start() for m in re.finditer(r"^\[rows\.joint_overrides\.\d\]", CHART, re.M)]
    j = CHART.index("severity = ", starts[1])
    text = CHART[:j] + CHART[j:].replace("severity = ", "severity = 99 # ", 1)
    with pytest.raises(FMECAError) as e:
        FMECAChart.from_toml(text, "chart.toml")
    msg = str(e.value)
    assert msg.startswith(f"chart.toml: line {_line_of_text(text, j)}: rows["), msg
    assert "(joint_overrides.5): severity: expected an integer in 1..10, got 99" in msg


def test_a_chart_from_a_dict_has_no_line():
    with pytest.raises(FMECAError, match=r"^<dict>: n_joints: required"):
        FMECAChart.from_dict({"rows": []})
