"""Diagnostics every HPM run records: the modified energy of §3.2.2 and its parts, the
fastest massive particle, particle count and total mass."""
import numpy as np
from mpi4py import MPI

from .base import Diagnostic


class Energy(Diagnostic):
    names = ("kinetic", "potential", "internal", "total")

    def compute(self, run):
        kin, pot, internal = run.model.energies()
        return dict(kinetic=kin, potential=pot, internal=internal, total=kin + pot + internal)

    def summary(self, run, series):
        kin = series["kinetic"]
        return dict(kinetic_energy_final=float(kin[-1]), kinetic_energy_max=float(np.max(kin)))


class MaxSpeed(Diagnostic):
    names = ("max_speed",)

    def compute(self, run):
        with run.particles.fields("V", "mass") as (V, m):
            speed2 = np.einsum("kd,kd->k", V, V)[m > 0]
            local = float(np.sqrt(np.max(speed2))) if speed2.shape[0] else 0.0
        return dict(max_speed=run.mpi.allreduce(local, op=MPI.MAX))

    def summary(self, run, series):
        return dict(max_speed_final=float(series["max_speed"][-1]))


class Mass(Diagnostic):
    names = ("particles", "mass")

    def compute(self, run):
        with run.particles.fields("mass") as m:
            local = float(np.sum(m))
        return dict(particles=run.particles.global_size, mass=run.mpi.allreduce(local))
