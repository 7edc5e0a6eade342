"""``python -m granstat.cli``: the ``granstat`` command."""

import sys

from granstat.cli.app import main

sys.exit(main())
