"""The `rilievo` command: the C++ CLI bundled inside the package, run in this process's place."""
import os
import sys
from pathlib import Path


def cli_path() -> Path:
    """Where the bundled `rilievo` executable lies (it finds its libraries beside the package)."""
    return Path(__file__).resolve().parent / "bin" / "rilievo"


def main() -> None:
    program = cli_path()
    if not os.access(program, os.X_OK):
        sys.exit(f"rilievo: the bundled executable {program} is missing or not executable")
    os.execv(program, [str(program), *sys.argv[1:]])


if __name__ == "__main__":
    main()
