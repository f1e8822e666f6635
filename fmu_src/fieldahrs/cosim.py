"""Compatibility: :mod:`fieldahrs.fmu.cosim`, the fmpy co-simulation (README: from fieldahrs.cosim import CoSimulation).

Re-exports its public names.  New code imports
:mod:`fieldahrs.fmu.cosim`.
"""
if __name__ == "__main__":  # pragma: no cover
    import runpy
    runpy.run_module("fieldahrs.fmu.cosim", run_name="__main__", alter_sys=True)
else:
    from .fmu.cosim import *  # noqa: F401,F403
    from .fmu.cosim import __all__  # noqa: F401
