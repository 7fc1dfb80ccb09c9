"""`python -m rilievo.batch ARGS` is the `rilievo-batch` command."""
import sys

from .command import main

if __name__ == "__main__":  # the local cluster's worker processes import this module again
    sys.exit(main())
