"""fieldahrs.studies: the experiments run with the estimators, and their reports.

It holds the paper's Monte Carlo studies (:mod:`~fieldahrs.studies.study`,
:mod:`~fieldahrs.studies.experiments`, on Dask), the BROAD real-data benchmark
(:mod:`~fieldahrs.studies.broad`), the other AHRS run side by side (:mod:`~fieldahrs.studies.peers`),
the timing benchmark (:mod:`~fieldahrs.studies.bench`), the day-long soak
(:mod:`~fieldahrs.studies.soak`), the plots (:mod:`~fieldahrs.studies.plotting`) and the
python-control observability, stability and tuning analysis (:mod:`~fieldahrs.studies.analysis`).
It builds on the core and :mod:`fieldahrs.sim` and needs the ``studies`` and ``analysis`` extras
(and ``peers`` for the other AHRS); nothing outside it imports it at import time.  Importing it
loads none of its modules.
"""
