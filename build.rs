//! Give every binary and test of this crate an rpath to libtorch and keep
//! `libtorch.so` linked (tch-rs issues #787, #806, #980; see shared/TORCH.md).
fn main() {
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath={dir}");
        println!("cargo:rustc-link-arg=-Wl,--no-as-needed");
        println!("cargo:rustc-link-arg=-ltorch");
    }
}
