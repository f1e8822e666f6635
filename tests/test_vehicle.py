"""Vehicle motion: kinematic consistency, the paper's path figures, user trajectories."""
import math

import numpy as np
import pytest

from fieldahrs.sim import vehicle as vh
from fieldahrs.metrics import quat_errors
from fieldahrs.rotation import quat_from_rotvec, quat_multiply


@pytest.fixture(scope="module")
def trajs():
    return {name: vh.scenario(name) for name in ("exp1_circle", "exp2_circle", "exp2_rectangle")}


def integrate_rates(tr):
    q = tuple(tr.quat[0])
    out = np.empty_like(tr.quat)
    out[0] = q
    w = 0.5 * (tr.omega[1:] + tr.omega[:-1]) * tr.dt
    for k in range(len(w)):
        q = quat_multiply(q, quat_from_rotvec(*w[k]))
        out[k + 1] = q
    return out


@pytest.mark.parametrize("name", ["exp2_rectangle", "exp1_circle"])
def test_integrated_body_rates_reproduce_attitude(trajs, name):
    tr = trajs[name]
    q = integrate_rates(tr)
    err = quat_errors(q, tr.quat)[0]
    assert err.max() < 5e-6, math.degrees(err.max())     # < 0.0003° after the whole mission


@pytest.mark.parametrize("name", ["exp1_circle", "exp2_circle", "exp2_rectangle"])
def test_integrated_velocity_reproduces_position(trajs, name):
    tr = trajs[name]
    p = tr.pos[0] + np.vstack([np.zeros(3), np.cumsum(0.5 * (tr.vel[1:] + tr.vel[:-1]) * tr.dt, axis=0)])
    assert np.abs(p - tr.pos).max() < 1e-5
    # and acceleration is the derivative of velocity
    dv = np.diff(tr.vel, axis=0) / tr.dt
    assert np.abs(dv - 0.5 * (tr.acc[1:] + tr.acc[:-1])).max() < 1e-4


@pytest.mark.parametrize("name,length,duration", [("exp1_circle", 264.0, 2060.0), ("exp2_circle", 282.7, None),
                                                   ("exp2_rectangle", 100.8, None)])
def test_path_lengths_and_durations_match_paper(trajs, name, length, duration):
    tr = trajs[name]
    assert abs(tr.path_length - length) < 0.01 * length
    if duration:
        assert abs(tr.duration - duration) < 0.01 * duration


def test_exp1_speed_when_moving(trajs):
    tr = trajs["exp1_circle"]
    s = np.linalg.norm(tr.vel, axis=1)
    moving = s > 1e-6
    assert abs(tr.path_length / (moving.sum() * tr.dt) - 0.21) < 0.01 * 0.21
    assert np.all(np.hypot(tr.pos[:, 0], tr.pos[:, 1] - 2.0) < 2.75)   # inside a 5.5 m pool


@pytest.mark.parametrize("name", ["exp2_circle", "exp2_rectangle"])
def test_exp2_ends_at_origin(trajs, name):
    assert np.abs(trajs[name].pos[-1]).max() < 1e-9


@pytest.mark.parametrize("name", ["exp1_circle", "exp2_circle", "exp2_rectangle"])
def test_motion_is_physically_plausible(trajs, name):
    tr = trajs[name]
    assert np.linalg.norm(tr.acc, axis=1).max() < 0.2                      # m/s²
    assert np.degrees(np.abs(tr.omega).max()) < 20.0                       # deg/s
    assert np.degrees(np.abs(tr.euler[:, :2]).max()) < 3.0                 # small sway
    assert np.degrees(np.abs(tr.euler[:, :2]).max()) > 0.5
    assert np.all(tr.euler[:, 2] > -math.pi) and np.all(tr.euler[:, 2] <= math.pi)


def test_static_scenario():
    tr = vh.static(duration=20.0, sway=vh.NO_SWAY)
    assert np.all(tr.vel == 0) and np.all(tr.omega == 0) and np.all(tr.euler == 0)
    assert len(tr) == 2001


def _write_csv(path, t, euler, vel, header="t,roll,pitch,yaw,vn,ve,vd"):
    with open(path, "w") as fh:
        fh.write(header + "\n")
        for row in np.column_stack([t, euler, vel]):
            fh.write(",".join(f"{v:.12g}" for v in row) + "\n")


def test_user_trajectory_from_csv(tmp_path):
    t = np.arange(0, 60.0001, 0.1)
    euler = np.column_stack([0.05 * np.sin(0.5 * t), 0.03 * np.cos(0.3 * t), 0.2 * t - 3.0])
    vel = np.column_stack([0.3 * np.cos(0.2 * t), 0.3 * np.sin(0.2 * t), 0.01 * np.ones_like(t)])
    p = tmp_path / "mission.csv"
    _write_csv(p, t, euler, vel)
    tr = vh.scenario(str(p), rate=50.0)
    assert tr.rate == 50.0 and abs(tr.duration - 60.0) < 1e-9
    tt = tr.t
    np.testing.assert_allclose(tr.euler[:, 0], 0.05 * np.sin(0.5 * tt), atol=1e-5)
    np.testing.assert_allclose(np.unwrap(tr.euler[:, 2]), 0.2 * tt - 3.0, atol=1e-6)
    # ω = E(x) ẋ with the analytic rates
    phi, th = 0.05 * np.sin(0.5 * tt), 0.03 * np.cos(0.3 * tt)
    dphi, dth, dpsi = 0.025 * np.cos(0.5 * tt), -0.009 * np.sin(0.3 * tt), 0.2
    wx = dphi - np.sin(th) * dpsi
    wy = np.cos(phi) * dth + np.sin(phi) * np.cos(th) * dpsi
    inner = slice(50, -50)   # spline end effects
    np.testing.assert_allclose(tr.omega[inner, 0], wx[inner], atol=2e-4)
    np.testing.assert_allclose(tr.omega[inner, 1], wy[inner], atol=2e-4)
    np.testing.assert_allclose(tr.pos[-1], [1.5 * np.sin(12.0), 1.5 * (1 - np.cos(12.0)), 0.6], atol=1e-4)
    q = integrate_rates(tr)
    assert quat_errors(q, tr.quat)[0].max() < 1e-3


@pytest.mark.parametrize("content,msg", [
    ("t,roll,pitch,yaw,vn,ve\n0,0,0,0,0,0\n", "lacks column.*vd"),
    ("t,roll,pitch,yaw,vn,ve,vd\n0,0,0,0,0,0,0\n1,0,0,x,0,0,0\n2,0,0,0,0,0,0\n3,0,0,0,0,0,0\n", "line 3.*'yaw'"),
    ("t,roll,pitch,yaw,vn,ve,vd\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n1,0,0,0,0,0,0\n3,0,0,0,0,0,0\n", "'t' must increase"),
    ("t,roll,pitch,yaw,vn,ve,vd\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n", "at least 4 rows"),
    ("t,roll,pitch,yaw,vn,ve,vd\n0,0,2,0,0,0,0\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n3,0,0,0,0,0,0\n", "'pitch'"),
    ("t,roll,pitch,yaw,vn,ve,vd\n0,0,0,0,0,nan,0\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n3,0,0,0,0,0,0\n", "'ve' is not finite"),
    ("", "empty"),
])
def test_malformed_csv_is_named(tmp_path, content, msg):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    with pytest.raises(ValueError, match=msg):
        vh.from_csv(p)


def test_missing_csv_file():
    with pytest.raises(ValueError, match="cannot read"):
        vh.from_csv("/nonexistent/mission.csv")


@pytest.mark.parametrize("call,msg", [
    (lambda: vh.scenario("exp3"), "unknown scenario"),
    (lambda: vh.exp1_circle(speed=-0.2), "speed"),
    (lambda: vh.exp2_circle(radius=0), "radius"),
    (lambda: vh.exp1_circle(duration=100), "too short"),
    (lambda: vh.static(rate=float("nan")), "rate"),
    (lambda: vh.mission([vh.Move(1.0, 0.2, turn=2)]), "turn"),
    (lambda: vh.mission(["north"]), "segment 0"),
])
def test_bad_configuration_is_named(call, msg):
    with pytest.raises(ValueError, match=msg):
        call()
