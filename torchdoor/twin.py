"""``python -m torchdoor.twin``: the command of :mod:`torchdoor.apps.twin`."""

from torchdoor.apps.twin import main

if __name__ == "__main__":
    raise SystemExit(main())
