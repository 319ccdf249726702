//! Caught panics as messages: the pipeline reports an item that panicked, and the decomposition
//! worker answers a backend's panic (parry's hull on some meshes) as that backend's failure.

/// What a panic said (its payload when it is text).
pub fn message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_else(|| "panic".into())
}
