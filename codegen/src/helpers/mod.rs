//! Shared WGSL helper functions. Each is emitted at most once per module,
//! in the order of [`all`] (the material and field helpers of [`shared`],
//! then the effect and rain helpers of [`effect`]), together with the
//! helpers it depends on.

mod effect;
mod shared;

mod helper;
pub use helper::Helper;

/// Every helper, in emission order: the material helpers, then those of
/// effects and rain.
fn all() -> impl Iterator<Item = &'static Helper> {
    shared::HELPERS.iter().chain(effect::helpers())
}

pub fn get(name: &str) -> Option<&'static Helper> {
    all().find(|h| h.name == name)
}

/// The helpers needed for `used` and everything they depend on, in
/// emission order.
pub fn closure(used: &std::collections::BTreeSet<&'static str>) -> Vec<&'static Helper> {
    let mut need: std::collections::BTreeSet<&'static str> = std::collections::BTreeSet::new();
    let mut todo: Vec<&'static str> = used.iter().copied().collect();
    while let Some(n) = todo.pop() {
        if need.insert(n)
            && let Some(h) = get(n)
        {
            todo.extend(h.deps.iter().copied());
        }
    }
    all().filter(|h| need.contains(h.name)).collect()
}
