"""``python -m polypus``: the command line (the same as ``polypus``)."""

from .cli import main

if __name__ == "__main__":
    main()
