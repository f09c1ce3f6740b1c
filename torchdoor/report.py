"""``python -m torchdoor.report``: the command of :mod:`torchdoor.apps.report`."""

from torchdoor.apps.report import main

if __name__ == "__main__":
    raise SystemExit(main())
