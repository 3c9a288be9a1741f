//! Shadow runs.
