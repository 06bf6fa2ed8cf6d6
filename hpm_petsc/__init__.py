"""hpm_petsc"""
