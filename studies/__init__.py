"""The applications, on top of the model (bearing_cy), the integration (solvers) and the
pictures (viz): the ``bearing-cy`` command line (:mod:`studies.cli`), the case vocabulary
(:mod:`studies.cases`), the job executors (:mod:`studies.jobs`), a run's numbers
(:mod:`studies.metrics`), the sweep engine (:mod:`studies.sweep`) and its dataset export
(:mod:`studies.dataset`), and the reproduction of Shah & Patel 2019 (:mod:`studies.shah2019`).
"""
