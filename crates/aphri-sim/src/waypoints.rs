//! Waypoint trajectories (placeholder).
