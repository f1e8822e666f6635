"""Compatibility: :mod:`fieldahrs.sim.synthetic`, the synthetic IMU data (the doctests of fieldahrs.base and fieldahrs.magbias import it from here).

Re-exports its public names.  New code imports
:mod:`fieldahrs.sim.synthetic`.
"""
if __name__ == "__main__":  # pragma: no cover
    import runpy
    runpy.run_module("fieldahrs.sim.synthetic", run_name="__main__", alter_sys=True)
else:
    from .sim.synthetic import *  # noqa: F401,F403
    from .sim.synthetic import __all__  # noqa: F401
