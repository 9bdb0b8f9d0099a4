"""The seed and the number of trials of the bundled build (free of heavy imports, so that
the command line can show them without MuJoCo)."""

DEFAULT_SEED = 20190101
DEFAULT_TRIALS = 6
