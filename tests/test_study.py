"""The study runner: tables, CSV, determinism."""
import csv
import io

import numpy as np
import pytest

from fieldahrs.studies.study import parse_estimator, run_study

SHORT = {"length": 25.2}


@pytest.fixture(scope="module")
def study():
    return run_study("exp2_rectangle", seed=4, estimators=["FM+bias", "FM", "EKF"], scenario_kw=SHORT,
                     reference="truth")


def test_tables_have_every_method_and_statistic(study):
    assert [r["method"] for r in study.attitude] == ["FM+bias", "FM", "EKF"]
    for r in study.attitude:
        assert set(r["stats"]) == {"Mn", "MnA", "Std", "PtP"}
        s = r["stats"]
        assert np.all(s["MnA"] >= np.abs(s["Mn"]) - 1e-12) and np.all(s["PtP"] >= 0)
    assert len(study.dead_reckoning) == 3
    # the simulated hard iron makes compensation pay off in heading
    assert study.stats("FM+bias")["MnA"][2] < study.stats("FM")["MnA"][2]


def test_text_and_csv(study, tmp_path):
    text = study.to_text()
    assert "FM+bias" in text and "distance" in text and "MnA yaw" in text
    path = tmp_path / "t.csv"
    study.to_csv(path)
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    assert [r["method"] for r in rows] == ["FM+bias", "FM", "EKF"]
    assert float(rows[0]["MnA_yaw_deg"]) == pytest.approx(study.stats("FM+bias")["MnA"][2])
    assert float(rows[1]["distance_m"]) == pytest.approx(study.dead_reckoning[1]["distance"])


def test_same_seed_same_tables(study):
    again = run_study("exp2_rectangle", seed=4, estimators=["FM+bias", "FM", "EKF"], scenario_kw=SHORT,
                      reference="truth")
    assert again.to_csv() == study.to_csv()
    other = run_study("exp2_rectangle", seed=5, estimators=["FM+bias"], scenario_kw=SHORT, reference="truth")
    assert other.stats("FM+bias")["Std"][2] != study.stats("FM+bias")["Std"][2]


@pytest.mark.parametrize("spec,msg", [("FMX", "unknown estimator"), ("EKF+horizontal", "unknown option"),
                                      ("", "name like"), (("FM",), "tuple")])
def test_bad_estimator_names(spec, msg):
    with pytest.raises(ValueError, match=msg):
        parse_estimator(spec)


def test_bad_study_arguments():
    with pytest.raises(ValueError, match="unknown scenario"):
        run_study("exp9", estimators=["FM"])
    with pytest.raises(ValueError, match="skip"):
        run_study("exp2_rectangle", estimators=["FM"], scenario_kw=SHORT, skip=1e6)
    with pytest.raises(ValueError, match="at least one"):
        run_study("exp2_rectangle", estimators=[], scenario_kw=SHORT)
