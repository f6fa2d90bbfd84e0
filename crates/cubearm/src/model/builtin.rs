//! Robot files built into the crate.

/// The names of the built-in robot files: `powercube6` (the paper's arm) and `puma560`.
pub fn builtin_names() -> &'static [&'static str] {
    &["powercube6", "puma560"]
}

/// The TOML text of a built-in robot file, or `None` for an unknown name.
pub fn builtin_toml(name: &str) -> Option<&'static str> {
    match name {
        "powercube6" => Some(include_str!("../../robots/powercube6.toml")),
        "puma560" => Some(include_str!("../../robots/puma560.toml")),
        _ => None,
    }
}
