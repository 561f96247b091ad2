"""``python -m reflexsim.cli``: the same as the ``reflexsim`` console script."""

import sys

from . import main

sys.exit(main())
