//! The numeric mode: the binary puts it in force before libtorch works, whatever environment it
//! was started with (read back from inside the process), and `mmots verify` recomputes the
//! committed lockfiles of the smoke spec and of the tiny learning chain from an empty store. On
//! a machine with another processor that is the cross-machine check of the reproducible mode.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mmots(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mmots"))
        .args(args)
        .env_remove("MMOTS_NUMERIC")
        .env_remove("MMOTS_STORE")
        .env_remove("MMOTS_REGISTRY")
        .envs(env.iter().copied())
        .output()
        .expect("run mmots")
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn numeric(args: &[&str], env: &[(&str, &str)]) -> serde_json::Value {
    let o = mmots(&[&["numeric"], args].concat(), env);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

/// Variables that would put libtorch in another numeric environment.
const OTHER: [(&str, &str); 5] = [
    ("MKL_CBWR", "AUTO"),
    ("ATEN_CPU_CAPABILITY", "avx2"),
    ("ONEDNN_MAX_CPU_ISA", "AVX2"),
    ("OMP_NUM_THREADS", "2"),
    ("MKL_NUM_THREADS", "2"),
];

#[test]
fn the_reproducible_mode_is_in_force_whatever_the_environment_says() {
    for env in [&OTHER[..], &[]] {
        let v = numeric(&[], env);
        let e = &v["environment"];
        assert_eq!(e["mode"], "reproducible", "{v}");
        assert_eq!(e["mkl_cbwr"], "COMPATIBLE", "{v}");
        assert_eq!(e["aten_capability"], "DEFAULT", "{v}");
        assert_eq!(e["onednn_max_cpu_isa"], "SSE41", "{v}");
        assert_eq!(v["key"]["onednn_max_cpu_isa"], "SSE41", "{v}");
        assert_eq!(e["threads"], 1, "{v}");
        assert!(e["mkl"].as_str().is_some_and(|s| s.contains("Intel")), "MKL's version is read: {v}");
        // The key of a reproducible artifact names no processor.
        assert!(v["key"].get("cpu").is_none(), "{v}");
    }
}

#[test]
fn the_fast_mode_uses_the_processors_kernels_and_its_key_names_them() {
    for (args, env) in [(&["--numeric", "fast"][..], &[][..]), (&[], &[("MMOTS_NUMERIC", "fast")])] {
        let v = numeric(args, env);
        let e = &v["environment"];
        assert_eq!(e["mode"], "fast", "{v}");
        assert_ne!(e["mkl_cbwr"], "COMPATIBLE", "{v}");
        assert!(e["onednn_max_cpu_isa"].is_null(), "oneDNN picks its kernels: {v}");
        if e["isa"] != "default" {
            assert_ne!(e["aten_capability"], "DEFAULT", "ATen picks vector kernels: {v}");
        }
        assert_eq!(v["key"]["cpu"], e["cpu"], "{v}");
        assert_eq!(v["key"]["aten_capability"], e["isa"], "{v}");
    }
    let o = mmots(&["numeric"], &[("MMOTS_NUMERIC", "quick")]);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("MMOTS_NUMERIC") && err.contains("'reproducible' or 'fast'"), "{err}");
}

fn experiments() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments")
}

#[test]
fn the_committed_lockfiles_verify_from_an_empty_store() {
    for spec in ["smoke.yaml", "tiny.yaml"] {
        let store = tempfile::tempdir().unwrap();
        let path = experiments().join(spec);
        let o = mmots(&["verify", path.to_str().unwrap(), "--quiet", "--store", store.path().to_str().unwrap()], &[]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{spec} does not reproduce its committed lockfile here:\n{out}\n{err}");
        let lock: serde_json::Value =
            serde_json::from_slice(&std::fs::read(experiments().join(spec.replace(".yaml", ".lock"))).unwrap())
                .unwrap();
        let n = lock["instances"].as_array().unwrap().len();
        assert!(out.contains(&format!("{n} instance(s) recomputed")) && out.contains(", 0 not;"), "{out}");
    }
}

#[test]
fn verify_names_the_instance_whose_locked_digest_was_changed() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::copy(experiments().join("smoke.yaml"), ws.path().join("smoke.yaml")).unwrap();
    let mut lock: serde_json::Value =
        serde_json::from_slice(&std::fs::read(experiments().join("smoke.lock")).unwrap()).unwrap();
    let entry = lock["instances"].as_array_mut().unwrap().iter_mut().find(|i| i["id"] == "eval[pursuers=3]").unwrap();
    let file = entry["outputs"].as_object().unwrap().keys().next().unwrap().clone();
    entry["outputs"][&file]["sha256"] = serde_json::json!("ab".repeat(32));
    std::fs::write(ws.path().join("smoke.lock"), serde_json::to_string_pretty(&lock).unwrap()).unwrap();
    let spec = ws.path().join("smoke.yaml");
    let store = ws.path().join("store");
    let args = ["verify", spec.to_str().unwrap(), "--quiet", "--store", store.to_str().unwrap()];
    let o = mmots(&args, &[]);
    let (out, err) = text(&o);
    assert!(!o.status.success(), "{out}");
    let n = lock["instances"].as_array().unwrap().len();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), n + 1, "a line per instance and a total:\n{out}");
    let bad: Vec<&str> = lines[..n].iter().copied().filter(|l| !l.ends_with(" same")).collect();
    // The changed one, with its file; the summary, which reads it, could not be compared.
    assert_eq!(bad.len(), 2, "{out}");
    assert!(
        bad[0].starts_with("eval[pursuers=3] ") && bad[0].contains(&format!("DIVERGED: {file}: abababababab -> ")),
        "{out}"
    );
    assert!(
        bad[1].starts_with("summary ") && bad[1].contains("not compared: its input eval[pursuers=3] diverged"),
        "{out}"
    );
    assert!(err.contains("2 instance(s) do not reproduce the lockfile; the first: eval[pursuers=3]"), "{err}");
    // With a sample, as many as asked are compared (and whatever inputs they need).
    let o = mmots(&[&args[..], &["--sample", "2"]].concat(), &[]);
    let (out, _) = text(&o);
    assert!(out.contains("(2 asked for)"), "{out}");
}

#[test]
fn status_says_when_the_lockfile_was_made_on_another_processor() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::copy(experiments().join("tiny.yaml"), ws.path().join("tiny.yaml")).unwrap();
    let mut lock: serde_json::Value =
        serde_json::from_slice(&std::fs::read(experiments().join("tiny.lock")).unwrap()).unwrap();
    let status = |lock: &serde_json::Value| {
        std::fs::write(ws.path().join("tiny.lock"), serde_json::to_string_pretty(lock).unwrap()).unwrap();
        let spec = ws.path().join("tiny.yaml");
        let store = ws.path().join("store");
        let o = mmots(&["status", spec.to_str().unwrap(), "--store", store.to_str().unwrap()], &[]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{out}\n{err}");
        out
    };
    // Made here (the committed lockfile comes from a machine like this one, or not): the note
    // appears exactly when the processor differs.
    let here = numeric(&[], &[]);
    let same =
        lock["made_on"]["cpu"] == here["environment"]["cpu"] && lock["made_on"]["isa"] == here["environment"]["isa"];
    assert_eq!(status(&lock).contains("made on another machine"), !same);
    lock["made_on"]["cpu"] = serde_json::json!("Imaginary CPU 9000");
    let out = status(&lock);
    assert!(out.starts_with("note: the lockfile was made on another machine: Imaginary CPU 9000"), "{out}");
    assert!(out.contains("`mmots verify` checks"), "{out}");
}
