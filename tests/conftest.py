"""Suite-wide settings: hypothesis runs derandomized, so every run of the suite (CI's
included) tries the same examples and a failure reproduces; ``HYPOTHESIS_PROFILE=explore``
draws fresh random examples instead (to hunt for new counterexamples, then pin each one
with ``@example``)."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("repeatable", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
