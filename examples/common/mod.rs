//! What the study examples share: their positional arguments.

/// The `i`-th command-line argument as a number, or `default` when it is absent or not one.
pub fn arg(i: usize, default: f64) -> f64 {
    std::env::args()
        .nth(i)
        .and_then(|a| a.parse().ok())
        .unwrap_or(default)
}
