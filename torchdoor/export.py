"""``python -m torchdoor.export``: the command of :mod:`torchdoor.apps.export`."""

from torchdoor.apps.export import main

if __name__ == "__main__":
    raise SystemExit(main())
