"""`python -m engine ...` is the `detf` command line."""
import sys

from engine.cli import main

sys.exit(main())
