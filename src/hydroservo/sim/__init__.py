"""The one simulation engine: hybrid model, compiled kernel, simulate, batch, reference."""
