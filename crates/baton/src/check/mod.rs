//! The independent checker (placeholder; being written).
