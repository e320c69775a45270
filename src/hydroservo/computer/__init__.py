"""The 1974 digital computer, bit-exact: PDP-9 words, FEEL, the A/D and D/A interface."""

__all__: list[str] = []
