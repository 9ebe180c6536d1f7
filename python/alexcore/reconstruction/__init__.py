"""Reconstruction: states from measurements. flight_path (EKF + RTS over a record: states, IMU
biases, wind; docs/reconstruction.md), camera (the on-board camera: projection, the canopy pose by
PnP, the relative-motion channels) and video (marker tracking in on-board video, docs/video.md)."""
