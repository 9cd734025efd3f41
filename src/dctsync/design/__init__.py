"""Synchroniser design: evaluate many designs in one call, and size a transmission's synchronisers.

:mod:`dctsync.design.sizing` holds :func:`size` (its search in :mod:`dctsync.design.search`, its result in
:mod:`dctsync.design.sizing_result`), :mod:`dctsync.design.evaluation` :func:`evaluate` and the judging of
designs, :mod:`dctsync.design.spec` the sizing-spec file (TOML, validated like the transmission file).
docs/design.md explains them.
"""

from dctsync.design import sizing
from dctsync.design.sizing import *  # noqa: F403  (the public names are sizing's __all__)

__all__ = list(sizing.__all__)
