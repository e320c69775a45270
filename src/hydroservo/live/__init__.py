"""The rig live: the computer and the plant as two processes exchanging words on a clock.

``docs/live.md`` explains the processes, the word format and the pacing.
"""

from __future__ import annotations

__all__: list[str] = []
