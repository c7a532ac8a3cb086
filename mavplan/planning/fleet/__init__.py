"""Planning a fleet: every vehicle's route, its predicted timeline, the stretches two routes
share, and a schedule of holds that keeps the vehicles apart (mavplan.scenario.fleet)."""
