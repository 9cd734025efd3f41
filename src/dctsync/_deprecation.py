"""Old public names that keep working for one minor release, with a warning naming the replacement.

The rule (CHANGELOG.md): a renamed public name works through the next minor release and warns with a
``DeprecationWarning`` that names its replacement; it is removed in the release after (0.3.0 for 0.2's).
"""

from __future__ import annotations

import functools
import warnings

#: The release whose names these are, and the release that removes them.
REMOVED_IN = "0.3.0"


def warn_renamed(old: str, new: str, note: str = "") -> None:
    """Warn once per call site that ``old`` is deprecated in favour of ``new``."""
    extra = f" ({note})" if note else ""
    warnings.warn(f"{old} is deprecated and will be removed in dctsync {REMOVED_IN}: use {new}{extra}",
                  DeprecationWarning, stacklevel=3)


def renamed_attribute(old: str, new: str, owner: str):
    """A read-only property ``old`` that warns and returns attribute ``new`` (a renamed dataclass field)."""

    def getter(self):
        warn_renamed(f"{owner}.{old}", f"{owner}.{new}")
        return getattr(self, new)

    getter.__name__ = old
    getter.__doc__ = f"Deprecated: the earlier name of :attr:`{new}` (removed in {REMOVED_IN})."
    return property(getter)


def renamed_keywords(**renames: str):
    """Accept the earlier keyword names of a function (``old=new``) with a warning naming the new one."""

    def decorate(function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            for old, new in renames.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{function.__name__}() got both {old}= (deprecated) and {new}=")
                    warn_renamed(f"{function.__name__}({old}=...)", f"{function.__name__}({new}=...)")
                    kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        return wrapper

    return decorate
