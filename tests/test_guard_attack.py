"""Attacks on the guard's return to the last consistent bias (:func:`fieldahrs.guard.guard_return`,
its Earth-field test): lasting hard-iron changes it must not pull back.

The Earth-field test takes a departure episode for a field of the world when the raw field less the
last consistent bias b_c has the learned norm and stays fixed in the world while the body turns.
Measured by the estimate's claimed change e = b - b_c alone (e turned with the gyro 6 µT from
itself), a short turn was enough: an open bias filter that overshoots (e larger than the part of
the change b_c does not hold) passed it on a change that is real and lasting, and the return
re-anchored the field state on the wrong bias.  The body must now also have turned by 60° (the
angle of the gyro's rotation since the test began).
"""
import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs.metrics import quat_errors
from fieldahrs.studies import campaign as C

HI_CHANGED = 2097152


def _hard_iron_run(method, seed, start, magnitude, duration, direction, after=300.0):
    """A lasting hard-iron ramp on the campaign's circle (noise ``seed``, ``after`` s past the
    ramp's end): the total error and σ (degrees), the status, the estimated and true hard iron,
    and the ramp's first and last samples."""
    traj, data = C.scenario(start + duration + after, seed)
    g, a, m = data.gyro.copy(), data.acc.copy(), data.mag.copy()
    k0 = int(round(start * C.RATE))
    body = np.zeros_like(m)                       # the change alone, for the true hard iron
    kw = dict(magnitude=magnitude, duration=duration, direction=direction)
    C.CLASSES["hard_iron_ramp"].func(np.zeros_like(g), np.zeros_like(a), body, k0, C.RATE, **kw)
    ns = C.CLASSES["hard_iron_ramp"].func(g, a, m, k0, C.RATE, **kw)
    est = (fa.FM(mag_ref=fa.base.MAG_REF_EXP1, bias_compensation=True) if method == "FM+bias"
           else fa.FMQ(mag_ref=fa.base.MAG_REF_EXP1))
    r = fa.run(est, g, a, m, data.dt)
    err = np.degrees(quat_errors(r.quat, traj.quat[:len(g)])[0])
    sigma = np.degrees(np.sqrt(np.sum(np.asarray(r.std) ** 2, axis=1)))
    return dict(err=err, sigma=sigma, status=np.asarray(r.status), bias=r.mag_bias,
                true=data.mag_bias + body, k0=k0, k_end=k0 + ns)


def test_lasting_ramp_is_not_pulled_back_into_a_silent_error():
    """An 8.9 µT hard-iron ramp over 60 s along (0.74, -0.35, -0.58) (noise seed 989), FMQ: the
    slow ramp is only partly learned (b_c follows the estimate, 5.6 µT short of the truth), the
    norm departs 80 s later and the open filter overshoots (e ~ 8 µT, mostly horizontal) until the
    Earth-field test fires at 198.2 s.  Back on b_c the field state is re-anchored on a bias 6.3 µT
    off (5.8 µT before the return): the error jumped from 0.2° to 23.9° within 2 s with status 0
    (3σ 19°) before the 60° rotation was asked for.  Without a return the episode runs on flagged
    (MAG_DISTURBED) and the largest silent error is 8.3°."""
    o = _hard_iron_run("FMQ", 989, 73.4759136845205, 8.903136005044669, 60.0,
                       (0.7381509386304681, -0.34588940581969274, -0.5792181892349884))
    err, sigma, st, k0 = o["err"], o["sigma"], o["status"], o["k0"]
    silent = (err > np.maximum(3.0 * sigma, 3.0)) & (st == 0)
    silent[:k0] = False
    assert C.silent_share(err, sigma, st, k0) <= 0.01          # the campaign's criterion
    assert np.max(np.where(silent, err, 0.0)) < 10.0           # never confidently 10° wrong


def test_body_step_along_the_turn_axis_is_kept():
    """An 8 µT hard-iron step along body z, the campaign circle's turn axis (where a body-fixed
    change looks fixed in the world to the Earth-field test): the guard learns it as a steady
    offset (``HARD_IRON_CHANGED`` at 102 s) and nothing pulls it back later; the estimate ends
    within 1.5 µT of the true hard iron and the error below 3°."""
    for sign in (1.0, -1.0):
        o = _hard_iron_run("FMQ", 0, 90.0, 8.0, 0.01, (0.0, 0.0, sign))
        st, k_end = o["status"], o["k_end"]
        hic = np.flatnonzero(st[k_end:] & HI_CHANGED)
        assert len(hic) > 0 and hic[-1] - hic[0] < 100, (sign, hic[:5])   # one episode, no return later
        assert np.linalg.norm(o["bias"][-1] - o["true"][-1]) < 1.5
        assert C.back_after(o["err"], k_end, C.RATE) is not None and o["err"][-1] < 3.0
