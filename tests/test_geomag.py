"""World Magnetic Model reference field and the ``fieldahrs geomag`` CLI."""
import json

import numpy as np
import pytest

from fieldahrs import cli

from fieldahrs.sim import geomag
@pytest.mark.parametrize("lon,expected", [(130.0, (30776, -4306, 37892)), (130.1, (30773, -4307, 37859))])
def test_reproduces_paper_table6(lon, expected):
    r = geomag.field_nT(35.0, lon, 0.0, "2019-01-09", model="WMM2015v2")
    got = (r["north_nT"], r["east_nT"], r["down_nT"])
    np.testing.assert_allclose(got, expected, atol=1.0)


def test_model_chosen_by_date_and_units():
    assert geomag.field_nT(35, 130, 0, "2019-01-09")["model"] == "WMM2015v2"
    assert geomag.field_nT(35, 130, 0, "2022-06-01")["model"] == "WMM2020"
    assert geomag.field_nT(35, 130, 0, "2026-12-13")["model"] == "WMM2025"
    np.testing.assert_allclose(geomag.field(35, 130, 0, "2019-01-09", "WMM2015v2") * 1000,
                               [30776.06, -4306.0, 37891.66], atol=0.01)


def test_dates_outside_validity_name_the_range():
    with pytest.raises(ValueError, match=r"WMM2015v2.*2015\.0 to 2020\.0"):
        geomag.field_nT(35, 130, 0, "2021-01-01", model="WMM2015v2")
    with pytest.raises(ValueError, match=r"2010\.0 to 2030\.0"):
        geomag.field_nT(35, 130, 0, "2035-01-01")


@pytest.mark.parametrize("kw,msg", [({"lat": 95}, "lat"), ({"lon": 200}, "lon"), ({"alt": -5000}, "alt"),
                                    ({"date": "9 Jan 2019"}, "ISO"), ({"model": "IGRF"}, "unknown model"),
                                    ({"lat": float("nan")}, "lat")])
def test_bad_arguments(kw, msg):
    args = dict(lat=35.0, lon=130.0, alt=0.0, date="2019-01-09")
    args.update(kw)
    with pytest.raises(ValueError, match=msg):
        geomag.field_nT(**args)


def test_cli_json(capsys):
    assert cli.main(["geomag", "--lat", "35", "--lon", "130", "--alt", "0", "--date", "2019-01-09",
                     "--model", "WMM2015v2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == {"north_nT", "east_nT", "down_nT", "model"}
    assert d["model"] == "WMM2015v2" and abs(d["north_nT"] - 30776) < 1


def test_cli_error_is_a_message_not_a_traceback(capsys):
    assert cli.main(["geomag", "--lat", "35", "--lon", "130", "--date", "2040-01-01"]) == 2
    err = capsys.readouterr().err
    assert "outside" in err and "Traceback" not in err


def test_cli_text_names_its_unit(capsys):
    """The default output stays in nT, each line saying so, and points to the µT of the FMU."""
    assert cli.main(["geomag", "--lat", "35", "--lon", "130", "--date", "2019-01-09", "--model", "WMM2015v2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "nT" in lines[0] and "µT" in lines[0] and "--fmu-params" in lines[0]
    assert lines[1:] == ["north 30776.1 nT", "east  -4306.0 nT", "down  37891.7 nT"]


def test_cli_fmu_params_are_the_field_in_uT(capsys):
    """``--fmu-params``: the FMU's mag_ref_north/east/down, µT = nT / 1000 exactly (the value
    :func:`geomag.field` gives the estimators), as ``name=value`` lines or one JSON object."""
    argv = ["geomag", "--lat", "35", "--lon", "130", "--date", "2019-01-09", "--model", "WMM2015v2", "--fmu-params"]
    ref = geomag.field(35, 130, 0, "2019-01-09", "WMM2015v2")
    assert cli.main(argv) == 0
    kv = dict(line.split("=") for line in capsys.readouterr().out.splitlines())
    assert list(kv) == ["mag_ref_north", "mag_ref_east", "mag_ref_down"]
    assert [float(v) for v in kv.values()] == ref.tolist()
    np.testing.assert_allclose(ref * 1000, [30776.06, -4306.0, 37891.66], atol=0.01)
    assert cli.main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {k: float(v) for k, v in kv.items()}
