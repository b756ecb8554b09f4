"""The project's plumbing, shared by every floor: one validation vocabulary
(:mod:`~bearing_cy.plumbing.validate`), cost limits (:mod:`~bearing_cy.plumbing.limits`), safe
output files and folders (:mod:`~bearing_cy.plumbing.output`) and clean process ends
(:mod:`~bearing_cy.plumbing.proc`). No physics lives here; the higher floors import these modules
by their public names.
"""
