"""A diagnostic (after Gusto's diagnostics): a small class with the time series it adds to
diagnostics.h5 (`names`), `setup(run)` once, `compute(run)` → {name: value} at each record
(collective: every rank returns the same values), and `summary(run, series)` → extra
summary.json entries from the recorded series (a dict name → array, identical on all ranks)."""


class Diagnostic:
    names = ()

    def setup(self, run):
        pass

    def compute(self, run):
        return {}

    def summary(self, run, series):
        return {}
