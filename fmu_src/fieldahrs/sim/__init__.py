"""fieldahrs.sim: the simulated vehicle and its sensors, the inputs the estimators are tested on.

It holds the vehicle trajectories (:mod:`~fieldahrs.sim.vehicle`), the AHRS/DVL sensor models
(:mod:`~fieldahrs.sim.sensors`), dead-reckoning navigation (:mod:`~fieldahrs.sim.navigation`),
noise-free synthetic IMU data (:mod:`~fieldahrs.sim.synthetic`), the World Magnetic Model
(:mod:`~fieldahrs.sim.geomag`) and the sensor faults injected into runs
(:mod:`~fieldahrs.sim.faults`).  It builds on the :mod:`fieldahrs` core and needs the ``sim``
extra (scipy, pygeomag); the core never imports it.  This package, with the core, is what the
``UUVSensors.fmu`` carries.  Importing it loads none of its modules.
"""
