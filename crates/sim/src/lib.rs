//! Simulation side of implab (placeholder).
