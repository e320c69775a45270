"""The words the computer and the plant exchange each update, as UDP datagrams on loopback.

One datagram each way per update. The computer's **D/A message** carries the 18-bit word
the program writes to its output channel (the channel's address bits and the 10-bit
field: FEEL's and FEEL2's position command ``io[IO_DA2]``, or with the loops in software
FEEL2's valve current ``io[IO_DA5]``) and the safety relay's state; the plant's **A/D
message** the force converter's 12-bit two's complement count and the converter's "not a
reading" flag (a broken wire, a NaN signal), and the position and tachometer converters'
counts (read by FEEL2 with the loops in software; 0 otherwise). What a real rig's I/O
needs is the first 16 bytes of the D/A message and the first 24 of the A/D message; the
A/D message's tail of six doubles is the monitor's view of the plant (angle, force, ...)
and is not read by the computer. The layout is in ``docs/live.md``.
"""

from __future__ import annotations

import struct

__all__ = ["AD_END", "AD_FINITE", "AD_SIZE", "DA_RAN", "DA_SIZE", "DA_STOP", "DA_VALVE_OFF",
           "MAGIC_AD", "MAGIC_DA", "MAGIC_PLANT", "TELEMETRY", "pack_ad", "pack_da",
           "unpack_ad", "unpack_da"]

MAGIC_DA = b"HSDA"
#: Computer -> plant, not a rig's word: new plant parameters (the path of a pickled
#: setup follows), applied before the update's D/A word (the page's settings while running).
MAGIC_PLANT = b"HSPM"
MAGIC_AD = b"HSAD"
#: D/A message flags: the program ran this update (else the latch held its word); the run
#: is over (the plant writes its record and exits); the safety layer has nulled the valve
#: (the relay: no valve current, the supply cut and the actuator's lines dumped, as
#: :func:`hydroservo.sim.faults.feel2_engine_update` models it; set with the loops in
#: software only, where the computer drives the valve).
DA_RAN, DA_STOP, DA_VALVE_OFF = 1, 2, 4
#: A/D message flags: the signal was a finite number; the plant has ended (diverged, or its
#: last update).
AD_FINITE, AD_END = 1, 2
#: The monitor's tail of the A/D message, in order.
TELEMETRY = ("t_s", "angle_rad", "force_lb", "load_pressure_psi", "valve_current_mA",
             "contact")

_DA = struct.Struct("<4sIIH2x")        # magic, update, D/A word, flags
_AD = struct.Struct("<4sIiH2xii6d")    # magic, update, A/D count, flags, position and
#                                        tach counts, telemetry
DA_SIZE, AD_SIZE = _DA.size, _AD.size


def pack_da(update: int, word: int, flags: int) -> bytes:
    """The D/A message of ``update``: the 18-bit word and :data:`DA_RAN`/:data:`DA_STOP`."""
    return _DA.pack(MAGIC_DA, update, word & 0o777777, flags)


def unpack_da(data) -> tuple[int, int, int] | None:
    """``(update, word, flags)`` of a D/A message, or None for anything else."""
    if len(data) != DA_SIZE or bytes(data[:4]) != MAGIC_DA:
        return None
    _, update, word, flags = _DA.unpack(data)
    return update, word, flags


def pack_ad(update: int, count: int, flags: int, telemetry, position: int = 0,
            tach: int = 0) -> bytes:
    """The A/D message of ``update``: the force count, :data:`AD_FINITE`/:data:`AD_END`,
    the six :data:`TELEMETRY` values, the position and tachometer counts."""
    return _AD.pack(MAGIC_AD, update, count, flags, position, tach, *telemetry)


def unpack_ad(data) -> tuple[int, int, int, tuple, int, int] | None:
    """``(update, count, flags, telemetry, position, tach)`` of an A/D message, or None for
    anything else."""
    if len(data) != AD_SIZE or bytes(data[:4]) != MAGIC_AD:
        return None
    _, update, count, flags, position, tach, *tele = _AD.unpack(data)
    return update, count, flags, tuple(tele), position, tach
