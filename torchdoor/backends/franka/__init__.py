"""A Franka over libfranka (franky-control), and its twin in franky-sim."""
