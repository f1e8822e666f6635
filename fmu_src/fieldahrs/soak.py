"""Compatibility: :mod:`fieldahrs.studies.soak`, the day-long soak (README: python -m fieldahrs.soak).

Re-exports its public names; ``python -m fieldahrs.soak`` runs it.  New code imports
:mod:`fieldahrs.studies.soak`.
"""
if __name__ == "__main__":  # pragma: no cover
    import runpy
    runpy.run_module("fieldahrs.studies.soak", run_name="__main__", alter_sys=True)
else:
    from .studies.soak import *  # noqa: F401,F403
    from .studies.soak import __all__  # noqa: F401
