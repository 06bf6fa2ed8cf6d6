"""Balanced initial states shared by the scenes (after Gusto's initialisation/)."""
