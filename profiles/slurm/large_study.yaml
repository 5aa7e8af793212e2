# The large Monte Carlo study (issue 11) for a cluster: 20 000 plants in 40 shard jobs of
# 500 plants; merged over config/config.yaml with --configfile. The first 20 000 plants of
# any study with this seed are the same plants (A-ROB-8), so the default run's 64 plants are
# the first 64 of these.
robustness:
  study:
    plants: 20000
    shard_size: 500
    band_plants: 256
