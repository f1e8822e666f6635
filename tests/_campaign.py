"""The fault campaign's runs the tests share (fieldahrs.studies.campaign, one class at a time)."""
import numpy as np

import fieldahrs as fa
from fieldahrs.metrics import quat_errors
from fieldahrs.studies import campaign as C


def campaign_run(name, method, start=30.0, after=60.0, seed=None, **over):
    """One run of the fault campaign's class ``name`` (its nominal parameters, or with ``seed``
    those :func:`~fieldahrs.studies.campaign.draw` draws around ``start`` on that seed's noise;
    ``over`` changing them) from ``start`` to ``after`` seconds past its end, through ``method``
    ("FM+bias" or "FMQ"): the batch result, the total error and σ (degrees), the fault's first and
    end samples and the faulty inputs.  The scenario's noise depends on its length, so a test that
    moves ``after`` moves its numbers."""
    c = C.CLASSES[name]
    p = {**(C.nominal(name, start) if seed is None else C.draw(name, seed, start)), **over}
    kw = {k: v for k, v in p.items() if k != "start"}
    k0 = int(round(p["start"] * C.RATE))
    dur = p.get("duration", 0.0)
    traj, data = C.scenario(p["start"] + dur + after + 1.0, 0 if seed is None else seed)
    g, a, m = data.gyro.copy(), data.acc.copy(), data.mag.copy()
    if name == "world_magnet":
        kw["euler"] = traj.euler
    ns = c.func(g, a, m, k0, C.RATE, **kw)
    est = (fa.FM(mag_ref=fa.base.MAG_REF_EXP1, bias_compensation=True) if method == "FM+bias"
           else fa.FMQ(mag_ref=fa.base.MAG_REF_EXP1))
    r = fa.run(est, g, a, m, data.dt)
    err = np.degrees(quat_errors(r.quat, traj.quat[:len(g)])[0])
    sigma = np.degrees(np.sqrt(np.sum(np.asarray(r.std) ** 2, axis=1)))
    return dict(r=r, err=err, sigma=sigma, k0=k0, k_end=k0 + ns, data=data, g=g, a=a, m=m, kw=kw)
