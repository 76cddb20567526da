"""``python -m drake_gov.cli``: the same as the ``drake-gov`` command."""

import sys

from drake_gov.cli import main

sys.exit(main())
