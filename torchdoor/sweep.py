"""``python -m torchdoor.sweep``: the command of :mod:`torchdoor.apps.sweep`."""

from torchdoor.apps.sweep import main

if __name__ == "__main__":
    raise SystemExit(main())
