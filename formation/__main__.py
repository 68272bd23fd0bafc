"""Entry point for ``python -m formation``."""

from formation.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
