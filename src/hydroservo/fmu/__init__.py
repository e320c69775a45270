"""The servo as an FMI 2.0 co-simulation FMU generated as C (``docs/fmu.md``)."""

__all__: list[str] = []
