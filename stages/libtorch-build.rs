//! Give every binary and test of a stage crate that links libtorch (`mmots-learn`,
//! `mmots-train`: both name this file as their build script) an rpath to libtorch and keep
//! `libtorch.so` linked (tch-rs issues #787, #806, #980; see shared/TORCH.md).
fn main() {
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath={dir}");
        println!("cargo:rustc-link-arg=-Wl,--no-as-needed");
        println!("cargo:rustc-link-arg=-ltorch");
    }
}
