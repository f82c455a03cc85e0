"""The host's localization pipeline: poll the Crazyflie, solve and filter, hand out poses."""
