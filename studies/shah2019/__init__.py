"""``bearing-cy reproduce shah2019``: the study of Shah & Patel (2019), Measurement 137,
535-555, reproduced: the paper's grid, a sensitivity study and a speed sweep, judged claim by
claim against the paper, and written as a report (docs/reproduction).

- :mod:`~studies.shah2019.study`: the paper's numbers and claims (cited data), the cases, how one
  case is read, running them;
- :mod:`~studies.shah2019.claims`: one judge per claim;
- :mod:`~studies.shah2019.tables`: the report's tables and :func:`analyse`;
- :mod:`~studies.shah2019.figures`: the report's figures;
- :mod:`~studies.shah2019.report`: :func:`reproduce`, :func:`render`, :func:`write_report`,
  :func:`report_from`.

Examples
--------
>>> from studies.shah2019 import study_cases
>>> grid, sens, speed = study_cases(reduced=True)
>>> len(grid), len(speed)
(20, 8)
"""
from .claims import JUDGES, claims
from .report import (DEFAULT_OUT, committed_report_dir, has_run, render, report_from, reproduce,
                     write_report)
from .study import (CLAIMS, PAPER, RULES, TREND_SHARE, case, case_summary, read_spectrum,
                    run_cases, scenario_of, study_cases)
from .tables import analyse, figure_cases, frequency_table, physics, sensitivity

__all__ = ["reproduce", "render", "write_report", "report_from", "committed_report_dir", "has_run",
           "DEFAULT_OUT", "analyse", "claims", "JUDGES",
           "study_cases", "run_cases", "case", "scenario_of", "case_summary", "read_spectrum",
           "figure_cases", "frequency_table", "physics", "sensitivity", "PAPER", "CLAIMS",
           "RULES", "TREND_SHARE"]
