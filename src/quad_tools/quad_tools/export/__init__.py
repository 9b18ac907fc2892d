"""A run's bag in the formats localisation tools read: TUM trajectories and the EuRoC MAV dataset layout."""
