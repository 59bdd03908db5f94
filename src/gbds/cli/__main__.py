"""``python -m gbds.cli``: the ``gbds`` command."""

import sys

from gbds.cli.main import main

sys.exit(main())
