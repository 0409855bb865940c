//! A shared library that is not a plugin: it exports a function, but no entry symbol.

/// Some unrelated export.
#[unsafe(no_mangle)]
pub extern "C" fn not_a_plugin() -> i32 {
    42
}
