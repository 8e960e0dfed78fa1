"""``python -m fuzz run [TARGET ...] --seconds N`` (see ``fuzz.run``)."""

from fuzz.run import main

raise SystemExit(main())
