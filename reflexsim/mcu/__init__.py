"""The firmware brain on an emulated ATmega328P: build (avr-gcc), simavr binding, co-simulation.

External programs stay behind this subpackage: :mod:`.build` drives avr-gcc and the Debian
Arduino core, :mod:`.simavr` wraps libsimavr through a small cffi shim, :mod:`.cosim` couples
the emulated MCU to the behavioural board.
"""
