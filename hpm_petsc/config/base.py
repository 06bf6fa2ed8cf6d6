"""Building blocks shared by every case schema.

All models forbid unknown keys and are strict about types; floats must be finite.
Every leaf can be overridden from the command line by a PETSc option named after its
path, sections joined by '_' (``time: {dt: ...}`` → ``-time_dt``).
"""
from typing import Annotated, List, Optional

from pydantic import BaseModel, ConfigDict, Field

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PositiveInt = Annotated[int, Field(gt=0)]
NonNegativeInt = Annotated[int, Field(ge=0)]


class Section(BaseModel):
    """A case-file section: unknown keys are errors, types are not coerced from strings."""

    model_config = ConfigDict(extra="forbid", strict=True, validate_default=True)


class OutputSection(Section):
    dir: str = Field("", description="output directory ('' → output/<case name>)")
    every: PositiveInt = Field(10, description="steps between diagnostics records")
    probes_every: PositiveInt = Field(1, description="steps between probe records (probes/*)")
    progress: Optional[bool] = Field(
        None, description="progress on rank 0: null = a live line on a terminal, else quiet; "
                          "true = plain lines every 10 % of long runs; false = none")
    checkpoint_every: NonNegativeInt = Field(
        0, description="steps between checkpoints (checkpoint.h5, continued by -restart FILE); "
                       "0 = only when stopped by SIGTERM/SIGINT")
    field_times: List[Annotated[float, Field(ge=0, allow_inf_nan=False)]] = Field(
        [], description="times at which grid fields (velocity, θ′) go to fields.h5")
    plots: bool = Field(True, description="write PNG figures at the end of the run")


__all__ = ["Finite", "Positive", "NonNegative", "PositiveInt", "NonNegativeInt", "Section",
           "OutputSection", "List"]
