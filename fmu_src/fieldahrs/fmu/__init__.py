"""fieldahrs.fmu: building, driving and timing the FMUs.

It holds the pythonfmu slave base of the project's Python FMUs (:mod:`~fieldahrs.fmu.fmi`),
the builder of the native C estimator FMU (:mod:`~fieldahrs.fmu.native_fmu`), the fmpy
co-simulation of the sensor and estimator FMUs (:mod:`~fieldahrs.fmu.cosim`) and its benchmark
(:mod:`~fieldahrs.fmu.fmubench`).  It needs the ``fmu`` extra (pythonfmu, fmpy).  Of it, only
:mod:`~fieldahrs.fmu.fmi` goes into ``UUVSensors.fmu`` (the slave class derives from it).
Importing it loads none of its modules.
"""
