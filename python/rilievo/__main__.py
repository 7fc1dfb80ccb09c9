"""`python -m rilievo ARGS` runs the bundled CLI, as the `rilievo` command does."""
from ._cli import main

main()
