from tests.solvers.base import SolverChecks
class TestCvode(SolverChecks):
    solver = "cvode"
    options = {}
