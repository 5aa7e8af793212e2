"""The Monte Carlo study of the robustness claims over uncertain plants."""
