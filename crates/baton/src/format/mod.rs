//! File formats (placeholder; being written).
pub mod plan;
