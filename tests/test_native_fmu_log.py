"""What the native estimator FMUs log: gate episodes in the convergence counted at terminate, not
logged; a stale magnetometer and bad inputs logged when an episode starts and when it ends (rate
limited, counted at terminate); a magnetometer in Gauss named as the likely cause; nothing for
FMQ's start-up."""
import numpy as np
import pytest

from _fmu_helpers import H, Inst, run


def test_gates_logged_by_episode(native, reference):
    """The glitch run's gate episodes (a gyro glitch at 1 s, a 10x field at 3.2-3.7 s) fall in the
    first 10 s after the filter starts, its convergence: not logged, but counted at terminate."""
    _, ref = reference
    inst = Inst(native[2]).initialise()
    try:
        run(inst, ref["_inputs"]["glitch"])
        assert not any("MAG_GATED" in m or "GATE_REANCHOR" in m for _, m in inst.messages), inst.messages
        inst.fmu.terminate()
        assert any(m.startswith("MAG_GATED: ") and "episode" in m for _, m in inst.messages), inst.messages
    finally:
        inst.fmu.freeInstance()


def test_stale_episode_logged_when_it_starts_and_when_it_ends(native, reference):
    """A frozen magnetometer on the tumble: MAG_STALE in status, one warning as the episode starts
    and one event as it ends, with their times."""
    u, _ = reference
    inst = Inst(native[2]).initialise()
    bad = u.copy()
    bad[100:160, 6:9] = bad[100, 6:9]                 # frozen for 0.6 s while the body tumbles
    try:
        out = run(inst, bad)
        assert np.isfinite(out).all()
        assert (out[100:160, 13].astype(int) & 524288).any()
        msgs = [m for _, m in inst.messages]
        starts = [m for m in msgs if "MAG_STALE (magnetometer stale" in m]
        ends = [m for m in msgs if "MAG_STALE ended" in m]
        assert len(starts) == 1 and len(ends) == 1, msgs
        assert 1.25 <= float(starts[0].split("t=")[1].split(" s")[0]) < 1.6, starts
        assert 1.6 <= float(ends[0].split("t=")[1].split(" s")[0]) < 1.7, ends
    finally:
        inst.close()


def test_bad_inputs_logged_per_episode_rate_limited_and_counted(native, biased):
    """A NaN gyro in five episodes: logged when each starts and ends, with its time; flicker
    within 1 s is one episode; a second start within 10 s of a logged one is counted, not logged,
    and the next logged start says so; terminate gives the samples and episodes."""
    x = biased.copy()                                  # 40 s of clean tumbling
    for a, b in [(2.0, 2.3), (2.5, 2.6), (5.0, 5.5), (20.0, 20.2), (30.0, 30.1)]:
        x[int(round(a / H)):int(round(b / H)), 0] = np.nan
    inst = Inst(native[2]).initialise()
    try:
        out = run(inst, x)
        assert np.isfinite(out).all()
        starts = [m for _, m in inst.messages if m.startswith("t=") and "GYRO_INVALID (" in m]
        ends = [m for _, m in inst.messages if "GYRO_INVALID ended" in m]
        assert [m.split(" s:")[0] for m in starts] == ["t=2", "t=20", "t=30"], starts
        assert "1 shorter episode since t=2 s not logged" in starts[1], starts
        assert [m.split(" s:")[0] for m in ends] == ["t=2.6", "t=20.2", "t=30.1"], ends
        inst.fmu.terminate()
        assert any(m.startswith("GYRO_INVALID: 120 samples in 4 episodes") for _, m in inst.messages), inst.messages
    finally:
        inst.fmu.freeInstance()


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_magnetometer_in_gauss_is_logged_with_its_likely_cause(native, biased, fmi):
    """The field 100 times small (Gauss): IMPLAUSIBLE from 2 s on and one warning naming Gauss."""
    x = biased[:400].copy()
    x[:, 6:9] /= 100.0
    inst = Inst(native[fmi], params={"method": 6}).initialise()
    try:
        out = run(inst, x)
        st = out[:, 13].astype(int)
        assert not (st[:199] & 4194304).any() and (st[205:] & 4194304).all()
        warn = [m for lv, m in inst.messages if lv == 1 and "IMPLAUSIBLE" in m]
        assert len(warn) == 1 and "Gauss" in warn[0], inst.messages
    finally:
        inst.close()


def test_nothing_logged_for_fmqs_start_up(native, biased):
    """FMQ on 40 s of clean tumbling with a 0.6-1.1 °/s gyro bias: its start-up disturbances
    (the field norm while the hard iron is learnt) are not logged; an input fault later is."""
    x = biased.copy()
    x[3000:3010, 6:9] = np.nan
    inst = Inst(native[2], params={"method": 6}).initialise()
    try:
        out = run(inst, x)
        warn = [m for st, m in inst.messages if st == 1]
        assert warn == [w for w in warn if "MAG_INVALID" in w] and len(warn) == 1, warn
    finally:
        inst.close()
