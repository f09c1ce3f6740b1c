"""``python -m torchdoor.library``: the command of :mod:`torchdoor.apps.library`."""

from torchdoor.apps.library import main

if __name__ == "__main__":
    raise SystemExit(main())
