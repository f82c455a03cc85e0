"""Links from the host to a Crazyflie's app channel: the transport interface and its URIs."""
