"""The exceptions of svrl. Each is an `SvrlError` and also the built-in
exception it is a kind of, so `except ValueError` catches a bad model or
observation as it catches NumPy's."""


class SvrlError(Exception):
    """Base class of every svrl exception."""


class ModelError(SvrlError, ValueError):
    """A model file svrl-core refuses (magic, version, CRC, structure,
    names, values), with the command line's message."""


class ObservationError(SvrlError, ValueError):
    """An observation of the wrong shape, NaN, infinite, or beyond what a
    model takes (±1e6)."""


class ParameterError(SvrlError, ValueError):
    """A learning parameter that is unknown, of the wrong type or out of
    range (the command line's messages, naming the key)."""


class EnvError(SvrlError, ValueError):
    """An environment svrl cannot learn in (continuous actions, an
    observation space that is not a flat box, a closed environment), or
    one that returned something unusable (an observation of another
    dimension, NaN, a reward beyond f32)."""


class LearnError(SvrlError, RuntimeError):
    """Learning failed (e.g. no trial ever reached a goal, so no model
    exists)."""


class ExportError(SvrlError, ValueError):
    """A model or a C name that `export_c` cannot use."""


class QuantizeError(SvrlError, ValueError):
    """A model that `quantize` cannot quantize."""
