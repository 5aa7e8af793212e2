"""The three H-infinity controllers: game theory, quasi-LPV and Markovian."""
