"""reflexsim: a robot gripper's bio-inspired reflex arc as a mixed-signal simulation."""

__version__ = "0.1.0"
