"""The simulated arena: DW1000 radios on a shared medium, each running the real C core, and a
simulated Crazyflie flying a ground-truth trajectory."""
