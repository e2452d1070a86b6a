//! The numeric environment libtorch computes in, and the two modes the program chooses.
//!
//! Float results of a training follow the kernels that MKL and ATen pick for the processor:
//! the same seed gives other weights on an AVX-512 Intel than on an AVX2 AMD. Both libraries
//! read their choice from the environment at first use (`MKL_CBWR` for MKL's conditional
//! numerical reproducibility, `ATEN_CPU_CAPABILITY` for ATen's vectorised kernels; libgomp
//! reads `OMP_NUM_THREADS` when it is loaded, before `main`), so a mode is settled by starting
//! the process with its variables set: the command line, which never loads libtorch, starts its
//! worker process with them ([`Mode::variables`]).
//!
//! - [`Mode::Reproducible`] (the default): MKL's COMPATIBLE branch (the one fixed branch every
//!   x86-64 processor accepts), ATen's `default` (baseline x86-64) kernels, oneDNN's SSE4.1
//!   kernels (`ONEDNN_MAX_CPU_ISA`: ATen hands some operators to oneDNN whatever its own
//!   capability, the exact GELU among them, and oneDNN picks its own kernels for the processor
//!   otherwise), one thread: the same bytes on every x86-64 machine with SSE4.1.
//! - [`Mode::Fast`]: whatever the processor does best (MKL's, ATen's and oneDNN's own
//!   choice), one thread: the same bytes only on the same kind of processor, so its stage keys carry the
//!   processor and its kernel path.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Environment variable that names the mode (`reproducible` or `fast`).
pub const MODE_ENV: &str = "MMOTS_NUMERIC";
/// The libtorch version `tch` is built against (its build script checks it).
pub const TORCH_VERSION: &str = "2.13.0";
/// Threads of every libtorch and MKL pool, in both modes: the pipeline runs stages side by
/// side instead, and a fixed count is part of reproducibility.
pub const THREADS: i32 = 1;

/// The variable oneDNN reads its widest kernels from at its first use.
pub const ONEDNN_ISA_ENV: &str = "ONEDNN_MAX_CPU_ISA";
/// oneDNN's kernels in the reproducible mode: SSE4.1, its narrowest (every x86-64 machine of
/// the last 15 years has it). Its exact GELU gives three different results with SSE4.1, AVX2
/// and AVX-512 kernels (docs/guide.md, "The same bytes on every machine").
pub const ONEDNN_REPRODUCIBLE_ISA: &str = "SSE41";

/// How libtorch computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The same bytes on every x86-64 machine (MKL COMPATIBLE, ATen `default`, oneDNN SSE4.1,
    /// one thread).
    #[default]
    Reproducible,
    /// The processor's best kernels: the same bytes only on the same processor.
    Fast,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Mode::Reproducible => "reproducible",
            Mode::Fast => "fast",
        })
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "reproducible" => Ok(Mode::Reproducible),
            "fast" => Ok(Mode::Fast),
            other => Err(format!("numeric mode '{other}': expected 'reproducible' or 'fast'")),
        }
    }
}

impl Mode {
    /// The mode named by `flag`, else by [`MODE_ENV`], else [`Mode::Reproducible`].
    pub fn choose(flag: Option<Mode>) -> Result<Mode, String> {
        match flag {
            Some(m) => Ok(m),
            None => match std::env::var(MODE_ENV) {
                Ok(s) if !s.is_empty() => s.parse().map_err(|e| format!("${MODE_ENV}: {e}")),
                _ => Ok(Mode::Reproducible),
            },
        }
    }

    /// The environment variables this mode sets (`Some`) or removes (`None`) before libtorch
    /// starts.
    pub fn variables(self) -> Vec<(&'static str, Option<&'static str>)> {
        let mut v =
            vec![("OMP_NUM_THREADS", Some("1")), ("MKL_NUM_THREADS", Some("1")), ("MKL_DYNAMIC", Some("FALSE"))];
        match self {
            Mode::Reproducible => {
                v.push(("MKL_CBWR", Some("COMPATIBLE")));
                v.push(("ATEN_CPU_CAPABILITY", Some("default")));
                v.push((ONEDNN_ISA_ENV, Some(ONEDNN_REPRODUCIBLE_ISA)));
            }
            Mode::Fast => {
                v.push(("MKL_CBWR", None));
                v.push(("ATEN_CPU_CAPABILITY", None));
                v.push((ONEDNN_ISA_ENV, None));
            }
        }
        v
    }

    /// What a stage key of a kind whose output depends on libtorch's kernels carries: the
    /// mode's fixed settings, and in the fast mode the processor and the kernel path it gets
    /// (MKL's branch for it, `mkl_auto_branch`, which only a process with libtorch can read,
    /// and ATen's widest kernels). Does no libtorch work (`mmots status` computes keys too).
    pub fn identity(self, mkl_auto_branch: Option<&str>) -> Identity {
        let (mkl, aten, onednn, cpu) = match self {
            Mode::Reproducible => {
                ("COMPATIBLE".to_string(), "default".to_string(), ONEDNN_REPRODUCIBLE_ISA.to_string(), None)
            }
            Mode::Fast => (
                mkl_auto_branch.unwrap_or("unknown").to_string(),
                isa().to_string(),
                "ALL".to_string(),
                Some(cpu_model()),
            ),
        };
        Identity {
            mode: self,
            torch: TORCH_VERSION.into(),
            mkl_cbwr: mkl,
            aten_capability: aten,
            onednn_max_cpu_isa: onednn,
            threads: THREADS,
            cpu,
        }
    }
}

/// What the key of a libtorch-dependent stage carries (see [`Mode::identity`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// The mode.
    pub mode: Mode,
    /// libtorch's version.
    pub torch: String,
    /// MKL's branch: `COMPATIBLE`, or in the fast mode the one MKL picks for this processor.
    pub mkl_cbwr: String,
    /// ATen's kernels: `default`, or in the fast mode the best the processor has.
    pub aten_capability: String,
    /// oneDNN's widest kernels: `SSE41`, or `ALL` (the processor's best) in the fast mode.
    pub onednn_max_cpu_isa: String,
    /// Thread count.
    pub threads: i32,
    /// The processor's model name (fast mode only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<String>,
}

/// The numeric environment a stage ran under, as recorded in its stored record.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Environment {
    /// The mode.
    pub mode: Mode,
    /// libtorch's version.
    pub torch: String,
    /// MKL's version string, read from the library.
    pub mkl: Option<String>,
    /// MKL's conditional numerical reproducibility branch, read back (`COMPATIBLE`, `AUTO`,
    /// `OFF`, an instruction set...).
    pub mkl_cbwr: Option<String>,
    /// The branch MKL's AUTO picks on this processor.
    pub mkl_auto_branch: Option<String>,
    /// ATen's kernel capability, read back (`DEFAULT`, `AVX2`, `AVX512`).
    pub aten_capability: Option<String>,
    /// oneDNN's cap on its kernels, as the process's environment gives it to oneDNN at its
    /// first use (`SSE41`; none: the processor's best). oneDNN does not export its query, so
    /// this is the variable, not a read-back. Records made before it existed have none.
    #[serde(default)]
    pub onednn_max_cpu_isa: Option<String>,
    /// libtorch's intra-op threads.
    pub threads: i32,
    /// The processor's model name.
    pub cpu: String,
    /// The widest vector extension the processor has, in ATen's terms (`avx512`, `avx2`,
    /// `default`).
    pub isa: String,
}

/// The processor's model name (`/proc/cpuinfo`), or `unknown`.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The widest kernels ATen could pick here: `avx512` (F, BW, VL, DQ), `avx2` (with FMA), or
/// `default`.
pub fn isa() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        let avx512 = std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq");
        if avx512 {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            return "avx2";
        }
    }
    "default"
}

/// MKL's branch constants (`mkl_cbwr.h`).
pub fn branch_name(b: i32) -> String {
    match b {
        0 => "OFF".into(),
        1 => "BRANCH_OFF".into(),
        2 => "AUTO".into(),
        3 => "COMPATIBLE".into(),
        4 => "SSE2".into(),
        6 => "SSSE3".into(),
        7 => "SSE4_1".into(),
        8 => "SSE4_2".into(),
        9 => "AVX".into(),
        10 => "AVX2".into(),
        11 => "AVX512_MIC".into(),
        12 => "AVX512".into(),
        13 => "AVX512_MIC_E1".into(),
        14 => "AVX512_E1".into(),
        other => format!("branch {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_parse_and_print() {
        for m in [Mode::Reproducible, Mode::Fast] {
            assert_eq!(m.to_string().parse::<Mode>().unwrap(), m);
        }
        assert!("quick".parse::<Mode>().unwrap_err().contains("expected 'reproducible' or 'fast'"));
    }

    #[test]
    fn the_fast_identity_names_the_processor_and_the_reproducible_one_does_not() {
        let r = Mode::Reproducible.identity(Some("AVX2"));
        assert_eq!(
            (r.mkl_cbwr.as_str(), r.aten_capability.as_str(), r.onednn_max_cpu_isa.as_str(), r.cpu.as_deref()),
            ("COMPATIBLE", "default", "SSE41", None)
        );
        let f = Mode::Fast.identity(Some("AVX2"));
        assert_eq!(f.cpu, Some(cpu_model()));
        assert_eq!((f.aten_capability.as_str(), f.mkl_cbwr.as_str()), (isa(), "AVX2"));
        assert_ne!(r, f);
    }
}
