"""Derived diagnostics (balance, frequencies) computed from model state or time series."""
