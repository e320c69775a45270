"""All matplotlib: figures drawn from arrays (an experiment's metrics and traces)."""

__all__: list[str] = []
