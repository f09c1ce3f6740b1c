"""``python -m torchdoor.learn``: the command of :mod:`torchdoor.apps.learn`."""

from torchdoor.apps.learn import main

if __name__ == "__main__":
    raise SystemExit(main())
