# SPDX-License-Identifier: GPL-2.0-or-later
"""`python -m workflow.cli`: the `wetshear` command."""
import sys

from workflow.cli.main import main

sys.exit(main())
