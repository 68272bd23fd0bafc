"""Entry point for ``python -m formation``: a wrong data folder or Ctrl-C while the package
loads is one line on stderr (exit 2 or 130), not a traceback."""

import sys

try:
    from formation.cli import main
except FileNotFoundError as err:  # the data folder (FORMATION_DATA) is wrong
    print(f"python -m formation: error: {err}", file=sys.stderr)
    raise SystemExit(2) from None
except KeyboardInterrupt:
    print("python -m formation: interrupted", file=sys.stderr)
    raise SystemExit(130) from None

if __name__ == "__main__":
    raise SystemExit(main())
