"""``python -m swingfree_core`` is the ``swingfree`` command."""

import sys

from .cli import main

sys.exit(main())
