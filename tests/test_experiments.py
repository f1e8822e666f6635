"""Monte Carlo reproduction of the paper's experiments (small versions)."""
import csv
import json

import numpy as np
import pytest

from fieldahrs.studies import experiments as ex
SHORT1 = {"duration": 200.0, "length": 25.13}
SHORT2 = {"length": 25.2}
QUIET = {"overrides": {k: 0.0 for k in ("gyro_noise_density", "gyro_bias_instability", "gyro_turn_on_bias",
                                        "gyro_scale_error", "acc_noise_density", "acc_bias_instability",
                                        "acc_turn_on_bias", "acc_scale_error", "mag_noise_density",
                                        "mag_turn_on_bias")},
         "hard_iron": (0.0, 0.0, 0.0), "soft_iron": ((1, 0, 0), (0, 1, 0), (0, 0, 1))}


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster
    out = {}
    for n in (1, 2):
        c = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
        out[n] = (c, Client(c))
    yield out
    for c, cl in out.values():
        cl.close()
        c.close()


def test_run_one_returns_statistics_only():
    r = ex.run_one(dict(scenario="exp2_rectangle", seed=1, methods=["FM+bias", "EKF"], scenario_kw=SHORT2))
    assert set(r["attitude"]) == {"FM+bias", "EKF"} and set(r["attitude"]["FM+bias"]) == {"Mn", "MnA", "Std", "PtP"}
    assert set(r["dr"]["EKF"]) == {"end", "distance"}
    assert len(json.dumps(r)) < 5000            # a run's result does not carry its time series


def test_noise_free_fm_yaw_error_is_small():
    r = ex.run_one(dict(scenario="exp1_circle", seed=0, methods=["FM+bias", "FM"], scenario_kw=SHORT1,
                        sensor_kw=QUIET, reference="truth"))
    for m in ("FM+bias", "FM"):
        assert r["attitude"][m]["MnA"][2] < 0.1, r["attitude"][m]     # first-order prediction lag only
        assert r["attitude"][m]["PtP"][2] < 0.5


def test_results_do_not_depend_on_the_number_of_workers(cluster):
    kw = dict(runs=3, methods=["FM+bias", "CF"], scenario_kw=SHORT2, progress=False)
    a = ex.monte_carlo("exp2_rectangle", client=cluster[1][1], **kw)
    b = ex.monte_carlo("exp2_rectangle", client=cluster[2][1], **kw)
    assert json.dumps(a.runs) == json.dumps(b.runs)
    assert [r["seed"] for r in a.runs] == [0, 1, 2]
    mean, std = a.attitude("FM+bias")["MnA"]
    assert mean.shape == (3,) and np.all(std > 0)      # different seeds, different noise


def test_reproduce_writes_tables_and_figures(tmp_path, monkeypatch):
    text = ex.reproduce("all", runs=2, out=tmp_path, workers=2, progress=False,
                        scenario_kw={"exp1_circle": SHORT1, "exp2_circle": {"length": 28.27}, "exp2_rectangle": SHORT2})
    for name in ("table3_exp1", "table4_exp2", "table5_timing"):
        assert (tmp_path / f"{name}.csv").exists() and (tmp_path / f"{name}.md").exists()
    for fig in ("fig4_yaw_error.png", "fig5_yaw_statistics.png", "fig8_dead_reckoning.png"):
        assert (tmp_path / fig).stat().st_size > 10000
    rows = list(csv.DictReader(open(tmp_path / "table3_exp1.csv")))
    assert [r["method"] for r in rows] == list(ex.EXP1_METHODS) + ["imufusion", "vqf"]
    assert "MnA_yaw_mean" in rows[0] and "PtP_roll_std" in rows[0]
    rows4 = list(csv.DictReader(open(tmp_path / "table4_exp2.csv")))
    assert {r["trajectory"] for r in rows4} == {"exp2_circle", "exp2_rectangle"}
    assert len(rows4) == 2 * len(ex.EXP2_METHODS)
    assert "Findings" in text and ("holds" in text)
    assert (tmp_path / "README.md").read_text().startswith("# Reproduction")


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown scenario"):
        ex.monte_carlo("exp9", runs=1)
    with pytest.raises(ValueError, match="runs"):
        ex.monte_carlo("exp2_rectangle", runs=0)
    with pytest.raises(ValueError, match="unknown estimator"):
        ex.monte_carlo("exp2_rectangle", runs=1, methods=["FMX"])


def test_fm_with_bias_compensation_has_the_smallest_yaw_peak_to_peak_in_experiment_1():
    """The paper's headline claim (Table 3): among the bias-compensated methods, FM's yaw error has
    the smallest peak-to-peak — here on the simulated experiment 1 (seed 0, 2060 s)."""
    from fieldahrs.studies.study import score_methods
    methods = ("FM+bias", "SR+bias", "NECF+bias", "EKF+bias", "CF+bias")
    _, _, _, rows = score_methods("exp1_circle", 0, methods)
    ptp = {r["method"]: r["stats"]["PtP"][2] for r in rows}
    assert min(ptp, key=ptp.get) == "FM+bias", ptp
