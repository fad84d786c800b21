//! The FMU's library is linked without debug information (`--strip-debug`:
//! its symbol table and exported `fmi2…` functions stay): an FMU is
//! shipped, and the debug sections of the twin and the standard library made
//! the release `.so` 123 MB where its code is under 5 MB. Set
//! `CRANETWIN_FMU_KEEP_DEBUG=1` while building to keep them (a debugger).
fn main() {
    println!("cargo:rerun-if-env-changed=CRANETWIN_FMU_KEEP_DEBUG");
    if std::env::var_os("CRANETWIN_FMU_KEEP_DEBUG").is_none_or(|v| v.is_empty() || v == "0") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--strip-debug");
    }
}
