"""Studies beyond the paper, one subpackage each; a study imports no other study."""
