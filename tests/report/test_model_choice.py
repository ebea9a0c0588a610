"""The report's "Model choice" section of ``identify --select cv``: its numbers are the choice's record."""

from __future__ import annotations

import html
import json
import re

import numpy as np
import pytest

from mdhcal.identification.cross_validation import Candidate, ModelChoice
from mdhcal.identification.parameters import ParameterSet, parameter_from_name
from mdhcal.report._model_choice import model_choice_section

from ..helpers import run


def _section(page: str) -> str:
    match = re.search(r'<section id="model-choice">(.*?)</section>', page, re.S)
    assert match, "the report has no model-choice section"
    return match.group(1)


def _rows(section: str) -> list[list[str]]:
    body = re.search(r"<tbody>(.*?)</tbody>", section, re.S).group(1)
    return [
        [html.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<td[^>]*>(.*?)</td>", row, re.S)]
        for row in re.findall(r"<tr[^>]*>(.*?)</tr>", body, re.S)
    ]


@pytest.fixture(scope="module")
def selected(tmp_path_factory):
    folder = tmp_path_factory.mktemp("choice")
    code, _, stderr = run("simulate", "--poses", 24, "--split", "--seed", 5, "-o", folder / "data.csv", "-q")
    assert code == 0, stderr
    out = folder / "calib"
    code, stdout, stderr = run("identify", "--data", folder / "data.csv", "--out", out, "--select", "cv", "--json")
    assert code == 0, stderr
    return (out / "report.html").read_text(encoding="utf-8"), json.loads(stdout)["model_selection"]


def test_the_section_shows_every_candidate_and_the_choice_of_the_record(selected) -> None:
    page, record = selected
    section = _section(page)
    rows = _rows(section)
    assert [r[0] for r in rows] == [c["name"] for c in record["candidates"]]
    fitted = [c for c in record["candidates"] if c["cv_rmse_mm"] is not None]
    lowest = min(fitted, key=lambda c: c["cv_rmse_mm"])
    bound = lowest["cv_rmse_mm"] + lowest["cv_rmse_se_mm"]
    for row, candidate in zip(rows, record["candidates"], strict=True):
        assert int(row[1]) == candidate["n_parameters"]
        if candidate["cv_rmse_mm"] is None:  # a fold could not be fitted
            assert row[2] == f"failed: {candidate['failure']}" and row[3:5] == ["", ""]
            continue
        assert float(row[2]) == pytest.approx(candidate["cv_rmse_mm"], abs=5e-5)
        assert float(row[3]) == pytest.approx(candidate["cv_rmse_se_mm"], abs=5e-5)
        assert row[4] == ("yes" if candidate["cv_rmse_mm"] <= bound else "no")
        assert row[5] == ("chosen" if candidate["name"] == record["chosen"] else "")
    text = html.unescape(re.sub(r"<[^>]+>", "", section))
    assert f"Chosen: {record['chosen']} ({len(record['parameters'])} parameters), by the one-standard-error" in text
    assert f"lowest CV RMSE is {lowest['cv_rmse_mm']:.4f} ± {lowest['cv_rmse_se_mm']:.4f} mm" in text
    assert f"at or below {bound:.4f} mm" in text
    assert f"Predicted hold-out accuracy: {record['predicted_rmse_mm']:.4f} mm" in text
    assert f"{record['n_folds']}-fold cross-validation on the 24 identification poses" in text
    expected = record["extrapolation"] or "none; every held-out pose lay within the joint ranges its fit saw"
    assert f"Extrapolation: {expected}" in text


def test_the_rule_picks_the_fewest_parameters_within_one_standard_error() -> None:
    def candidate(name: str, n: int, rmse: float, se: float) -> Candidate:
        parameters = ParameterSet(tuple(parameter_from_name(f"dd{k}") for k in range(1, n + 1)))
        return Candidate(name, name, parameters, rmse, (rmse,), se)

    candidates = (candidate("small", 2, 1.05e-4, 3e-6), candidate("large", 5, 1.00e-4, 6e-6))
    candidates += (candidate("broken", 3, float("inf"), float("inf")),)
    choice = ModelChoice(candidates, 0, (np.arange(3), np.arange(3, 6)), 4)
    rows = _rows(model_choice_section(choice, "the sweep of joint 2 lies wholly in one fold"))
    assert rows[0][2:] == ["0.1050", "0.0030", "yes", "chosen"]  # 0.105 <= 0.100 + 0.006
    assert rows[1][2:] == ["0.1000", "0.0060", "yes", ""]
    assert rows[2][2] == "failed: " and rows[2][4] == ""
    text = model_choice_section(choice, "the sweep of joint 2 lies wholly in one fold")
    assert "Extrapolation: the sweep of joint 2 lies wholly in one fold" in text
    assert "2-fold cross-validation on the 6 identification poses" in text
