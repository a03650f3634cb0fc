"""``python -m cosim.cli``: the ``satsta`` command."""

import sys

from cosim.cli import main

sys.exit(main())
