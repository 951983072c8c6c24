import sys

from scourwatch.cli import main

sys.exit(main())
