//! What a helper is: its name, the helpers it calls, its WGSL. Below the
//! tables of helpers and the closure over them.

/// A shared WGSL helper function.
pub struct Helper {
    pub name: &'static str,
    pub deps: &'static [&'static str],
    pub code: &'static str,
}
