"""The linear servo as python-control named blocks: plant, control laws, loops."""

__all__: list[str] = []
