"""The control lines of the emulated bench (``reflexsim serve``'s standard input), as text.

Kept apart from :mod:`reflexsim.mcu.serve` (which parses them) so that the command line can
show them in ``reflexsim serve --help`` without importing the emulator.
"""

__all__ = ["CONTROL_HELP"]

CONTROL_HELP = """control lines (stdin of `reflexsim serve`), one per line:
  object <degC>          temperature of the next object placed
  ambient <degC>         ambient air (applies from the next placement)
  contact_delay <s>      delay from GRIP (or place) to thermal contact
  place [delay_s]        place the object now (contact after delay_s, default contact_delay)
  remove                 take the object away (bead cools in air)
  grip_places on|off     whether the firmware's GRIP places the object (default on)
  status                 print the emulator's state as one line
  quit                   exit (as SIGINT/SIGTERM)"""
