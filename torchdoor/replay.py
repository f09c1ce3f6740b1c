"""``python -m torchdoor.replay``: the command of :mod:`torchdoor.apps.replay`."""

from torchdoor.apps.replay import main

if __name__ == "__main__":
    raise SystemExit(main())
