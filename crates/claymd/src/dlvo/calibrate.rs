//! Calibration (filled below).
