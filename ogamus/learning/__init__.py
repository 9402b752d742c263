"""Learning: datasets extracted from recordings, small torch models, training, and the ``learned`` plug-ins.

Importing the package registers ``learned`` in ``DETECTORS`` and ``PREDICTORS`` (``plugins``) without
importing torch; the models, training and inference modules import it themselves.
"""

from ogamus.learning import plugins as _plugins  # noqa: F401  (registers the learned plug-ins)
