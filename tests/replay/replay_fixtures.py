"""Constants shared by the replay tests and their fixtures (a module of its own: ``conftest`` is not
importable by name when several test folders have one)."""

STEPS = 12
NOISY_ARGS = {"seed": 3}
