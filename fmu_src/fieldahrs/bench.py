"""Compatibility: :mod:`fieldahrs.studies.bench`, the timing benchmark (README: python -m fieldahrs.bench).

Re-exports its public names; ``python -m fieldahrs.bench`` runs it.  New code imports
:mod:`fieldahrs.studies.bench`.
"""
if __name__ == "__main__":  # pragma: no cover
    import runpy
    runpy.run_module("fieldahrs.studies.bench", run_name="__main__", alter_sys=True)
else:
    from .studies.bench import *  # noqa: F401,F403
    from .studies.bench import __all__  # noqa: F401
