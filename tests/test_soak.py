"""The one-hour version of the day-long run (``fieldahrs soak``)."""
import numpy as np

from fieldahrs.studies.soak import format_rows, soak, survey_hour


def test_survey_hour_is_an_hour_with_its_faults_in_it():
    traj, data, faults = survey_hour(0)
    assert len(traj) == 360000
    assert len(faults) == 2
    for name, k, n in faults:
        assert n >= 1 and 0 < k < len(traj)
    assert np.all(np.isfinite(traj.euler))


def test_one_hour_soak():
    rows = soak(hours=1.0, period=900.0)
    text = format_rows(rows)
    assert len(rows) == 8, text
    for m in ("FM+bias", "FMQ"):
        r = [row for row in rows if row["method"] == m]
        rms = np.array([row["rms"] for row in r])
        assert np.all(np.isfinite(rms)), text
        # the error does not grow from quarter to quarter (bounded by the first quarter's)
        assert rms[-1].max() <= 1.5 * rms[0].max() + 0.5, text
        assert rms[1:, 2].max() < 3.0, text        # (the first quarter holds the start-up)
        assert rms[0].max() < 5.0, text
        for row in r:
            assert row["asym"] == 0.0, text            # P exactly symmetric
            assert row["min_eig"] > 0.0, text          # and positive definite
            assert np.isfinite(row["cond"]), text
            assert row["hard_iron"] < 3.0, text
