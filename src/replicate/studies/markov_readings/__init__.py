"""The named readings of the Markov-jump design and the account of the paper's gamma."""
