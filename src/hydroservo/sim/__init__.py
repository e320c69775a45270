"""The one simulation engine: hybrid model, compiled kernel, simulate, batch, reference."""

__all__: list[str] = []
