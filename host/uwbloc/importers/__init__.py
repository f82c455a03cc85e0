"""Logs recorded by other systems, read into uwbloc's recording files (`uwbloc import`).

usdlog.py decodes the Crazyflie's uSD-card event log; usd_files.py turns its events into
ranges.csv, tdoa.csv, truth.csv and imu.csv (docs/usd-import.md)."""
