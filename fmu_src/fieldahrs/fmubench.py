"""Compatibility: :mod:`fieldahrs.fmu.fmubench`, the FMU benchmark (README: python -m fieldahrs.fmubench).

Re-exports its public names; ``python -m fieldahrs.fmubench`` runs it.  New code imports
:mod:`fieldahrs.fmu.fmubench`.
"""
if __name__ == "__main__":  # pragma: no cover
    import runpy
    runpy.run_module("fieldahrs.fmu.fmubench", run_name="__main__", alter_sys=True)
else:
    from .fmu.fmubench import *  # noqa: F401,F403
    from .fmu.fmubench import __all__  # noqa: F401
