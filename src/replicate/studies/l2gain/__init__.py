"""The empirical L2 gains of every design beside the gamma it certifies."""
