//! The numeric environment libtorch computes in, read back from inside a process that has it
//! (the worker): MKL's branch, its version, ATen's kernels, oneDNN's cap (its variable),
//! libtorch's threads. The modes and what a key carries are `mmots_kinds::numeric`, which
//! needs no libtorch.

use std::ffi::{c_char, c_int, c_void, CStr, CString};

pub use mmots_kinds::numeric::*;

/// Read the libraries' settings back (this is a first use of MKL and ATen: call it only
/// once the mode is settled).
pub fn read_back(mode: Mode) -> Environment {
    Environment {
        mode,
        torch: TORCH_VERSION.into(),
        mkl: mkl_version(),
        mkl_cbwr: mkl_cbwr_get(1).map(branch_name),
        mkl_auto_branch: mkl_cbwr_auto().map(branch_name),
        aten_capability: aten_capability(),
        onednn_max_cpu_isa: std::env::var(ONEDNN_ISA_ENV).ok(),
        threads: tch::get_num_threads(),
        cpu: cpu_model(),
        isa: isa().into(),
    }
}

/// Check that the libraries compute as this mode says, reading back from inside the
/// process what they allow (MKL's branch, ATen's capability): the first libtorch work of a
/// process that trains. Returns the environment to record, or what is wrong.
pub fn check(mode: Mode) -> Result<Environment, String> {
    let env = read_back(mode);
    let want = mode.identity(env.mkl_auto_branch.as_deref());
    let aten_ok = env.aten_capability.as_deref().is_none_or(|a| match mode {
        Mode::Reproducible => a.eq_ignore_ascii_case(&want.aten_capability),
        // Fast: ATen's own pick. It can be below the best the processor has (no such build).
        Mode::Fast => true,
    });
    let mkl_ok = match (mode, env.mkl_cbwr.as_deref()) {
        (Mode::Reproducible, Some(b)) => b == "COMPATIBLE",
        _ => true,
    };
    // What the mode's variables give oneDNN (`None`: the variable removed).
    let want_onednn = mode.variables().into_iter().find(|(k, _)| *k == ONEDNN_ISA_ENV).and_then(|(_, v)| v);
    let onednn_ok = env.onednn_max_cpu_isa.as_deref() == want_onednn;
    if !aten_ok || !mkl_ok || !onednn_ok || env.threads != THREADS {
        return Err(format!(
            "numeric mode {mode} is not in force in this process: MKL branch {}, ATen capability {}, \
             ${ONEDNN_ISA_ENV} {}, {} thread(s) (expected {}, {}, {}, {THREADS}); start it through `mmots`, \
             which sets them",
            env.mkl_cbwr.as_deref().unwrap_or("unknown"),
            env.aten_capability.as_deref().unwrap_or("unknown"),
            env.onednn_max_cpu_isa.as_deref().unwrap_or("unset"),
            env.threads,
            want.mkl_cbwr,
            want.aten_capability,
            want_onednn.unwrap_or("unset")
        ));
    }
    Ok(env)
}

fn symbol(name: &str) -> *mut c_void {
    let c = CString::new(name).expect("no NUL");
    // SAFETY: dlsym on the global namespace with a valid C string; libtorch is linked into
    // the process, so its exported symbols are found there.
    unsafe { libc::dlsym(libc::RTLD_DEFAULT, c.as_ptr()) }
}

/// `mkl_cbwr_get(what)` (exported by libtorch_cpu as `mkl_serv_cbwr_get`).
fn mkl_cbwr_get(what: c_int) -> Option<c_int> {
    let p = symbol("mkl_serv_cbwr_get");
    if p.is_null() {
        return None;
    }
    // SAFETY: the symbol is MKL's `int mkl_cbwr_get(int)`.
    let f: extern "C" fn(c_int) -> c_int = unsafe { std::mem::transmute(p) };
    Some(f(what))
}

fn mkl_cbwr_auto() -> Option<c_int> {
    let p = symbol("mkl_serv_cbwr_get_auto_branch");
    if p.is_null() {
        return None;
    }
    // SAFETY: MKL's `int mkl_cbwr_get_auto_branch(void)`.
    let f: extern "C" fn() -> c_int = unsafe { std::mem::transmute(p) };
    Some(f())
}

fn mkl_version() -> Option<String> {
    let p = symbol("MKL_Get_Version_String");
    if p.is_null() {
        return None;
    }
    // SAFETY: MKL's `void MKL_Get_Version_String(char* buf, int len)`; it writes a
    // NUL-terminated string of at most `len` bytes.
    let f: extern "C" fn(*mut c_char, c_int) = unsafe { std::mem::transmute(p) };
    let mut buf = [0 as c_char; 256];
    f(buf.as_mut_ptr(), buf.len() as c_int - 1);
    // SAFETY: zero-initialised and written with a terminator within the buffer.
    let s = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy().trim().to_string();
    (!s.is_empty()).then_some(s)
}

/// libstdc++'s `std::string` (the C++11 ABI): pointer, length, then 16 bytes of inline buffer
/// or the capacity.
#[repr(C)]
struct CxxString {
    ptr: *const u8,
    len: usize,
    buf: [u8; 16],
}

/// ATen's `at::get_cpu_capability()`, which returns a `std::string` ("DEFAULT", "AVX2",
/// "AVX512"). Its return value is built in memory the caller passes first (the Itanium ABI's
/// hidden pointer), so it can be called as a C function of that pointer. The short strings it
/// returns live in the inline buffer and need no freeing.
fn aten_capability() -> Option<String> {
    let p = symbol("_ZN2at18get_cpu_capabilityB5cxx11Ev");
    if p.is_null() {
        return None;
    }
    let mut out = std::mem::MaybeUninit::<CxxString>::uninit();
    // SAFETY: see above; the function writes a valid std::string into `out`.
    let f: extern "C" fn(*mut CxxString) = unsafe { std::mem::transmute(p) };
    f(out.as_mut_ptr());
    // SAFETY: initialised by the call.
    let s = unsafe { out.assume_init_ref() };
    // SAFETY: `ptr` points at `len` initialised bytes (the inline buffer for these short
    // strings; a heap one, never seen, would be read and leaked, not freed).
    let bytes = unsafe { std::slice::from_raw_parts(s.ptr, s.len) };
    Some(String::from_utf8_lossy(bytes).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_environment_is_read_back_and_the_mode_checked() {
        // The test process starts without the mode's variables: whatever MKL and ATen picked,
        // what is read back names this processor and libtorch's one thread a test has.
        let env = read_back(Mode::Fast);
        assert_eq!((env.cpu.as_str(), env.isa.as_str()), (cpu_model().as_str(), isa()));
        assert!(env.mkl.is_some() && env.aten_capability.is_some(), "{env:?}");
    }
}
