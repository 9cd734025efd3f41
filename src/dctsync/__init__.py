"""dctsync: drag torque at the synchronisers of a wet dual clutch transmission.

Component drag models (:mod:`dctsync.drag`), ATF properties (:mod:`dctsync.fluid`), their
reflection to the synchroniser of a target gear (:mod:`dctsync.transmission`, :mod:`dctsync.reflection`),
and the engagement simulation (:mod:`dctsync.shift`).
"""

from dctsync._version import __version__
