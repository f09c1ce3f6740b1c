"""``python -m torchdoor.check``: the command of :mod:`torchdoor.apps.check`."""

from torchdoor.apps.check import main

if __name__ == "__main__":
    raise SystemExit(main())
