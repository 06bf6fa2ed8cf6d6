"""Measurements shared by the study scripts (scripts/study_*.py) and their tests: functions of
recorded time series, no runs."""
