"""Case files: schema (pydantic), YAML loading, PETSc-option overrides."""
