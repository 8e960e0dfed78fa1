"""python -m animkit"""

import sys

from animkit.cli import main

sys.exit(main())
