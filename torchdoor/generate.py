"""``python -m torchdoor.generate``: the command of :mod:`torchdoor.apps.generate`."""

from torchdoor.apps.generate import main

if __name__ == "__main__":
    raise SystemExit(main())
