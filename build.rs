//! Give `mmots-worker`, the only binary of this crate that links libtorch, an rpath to
//! libtorch and keep `libtorch.so` linked (tch-rs issues #787, #806, #980; see
//! shared/TORCH.md). `mmots` must not link it, so that its commands start without loading it.
//! The stage crates that link libtorch share `stages/libtorch-build.rs` for their own tests.
fn main() {
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg-bin=mmots-worker=-Wl,-rpath={dir}");
        println!("cargo:rustc-link-arg-bin=mmots-worker=-Wl,--no-as-needed");
        println!("cargo:rustc-link-arg-bin=mmots-worker=-ltorch");
    }
}
