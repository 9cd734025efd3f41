"""Errors the command line catches by class: defined here, apart from the models that raise them, so that
``dctsync --help`` and ``--version`` need not load the compiled drag models to know them."""


class NoEquilibriumError(ValueError):
    """The drags on the target side balance at no speed (no free-wheeling speed exists)."""
