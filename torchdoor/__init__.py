"""torchdoor: door opening with PI² and a Niemeyer-Slotine style controller, in PyTorch."""

__version__ = "0.1.0"
