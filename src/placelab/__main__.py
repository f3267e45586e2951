"""``python -m placelab`` runs the CLI."""

import sys

from placelab.cli.app import main

sys.exit(main())
