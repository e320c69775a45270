"""``python -m hydroservo``: the command line, as the ``hydroservo`` script runs it."""

from .cli import script

__all__: list[str] = []

if __name__ == "__main__":
    script()
