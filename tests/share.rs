//! Sharing against a real S3-compatible server (SeaweedFS, started by `scripts/s3 start`,
//! on 127.0.0.1): data sets pushed and pulled, the artifact cache of `mmots run --remote`,
//! every fault the issue names, and Minari exports loaded by `minari.load_dataset`. Where the
//! script cannot start the server (no PyPI), every test says SKIPPED and checks nothing.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The server's environment (`scripts/s3 env`), or why there is none.
fn server() -> &'static Result<Vec<(String, String)>, String> {
    static S: OnceLock<Result<Vec<(String, String)>, String>> = OnceLock::new();
    S.get_or_init(|| {
        let script = root().join("scripts/s3");
        let o = Command::new(&script).arg("start").output().map_err(|e| e.to_string())?;
        if !o.status.success() {
            return Err(String::from_utf8_lossy(&o.stderr).trim().to_string());
        }
        let b = Command::new(&script).args(["bucket", BUCKET]).output().map_err(|e| e.to_string())?;
        if !b.status.success() {
            return Err(format!("scripts/s3 bucket {BUCKET}: {}", String::from_utf8_lossy(&b.stderr)));
        }
        let env = Command::new(&script).arg("env").output().map_err(|e| e.to_string())?;
        Ok(String::from_utf8_lossy(&env.stdout)
            .split_whitespace()
            .filter_map(|w| w.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect())
    })
}

const BUCKET: &str = "mmots-test";

fn var(name: &str) -> String {
    server().as_ref().unwrap().iter().find(|(k, _)| k == name).map(|(_, v)| v.clone()).unwrap()
}

/// `None` (after saying why) when there is no server.
fn up() -> Option<()> {
    match server() {
        Ok(_) => Some(()),
        Err(why) => {
            eprintln!("SKIPPED: scripts/s3 could not start the S3-compatible server here: {why}");
            None
        }
    }
}

/// A workspace: a folder with copies of the specs, its own remotes file, and a fresh prefix
/// on the server (`s3://mmots-test/<test>-<pid>-<ns>`).
struct Ws {
    dir: tempfile::TempDir,
    url: String,
    prefix: String,
}

impl Ws {
    fn new(test: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        for spec in ["smoke.yaml", "tiny.yaml"] {
            std::fs::copy(root().join("experiments").join(spec), dir.path().join(spec)).unwrap();
        }
        let ns = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos();
        let prefix = format!("{test}-{}-{ns}", std::process::id());
        let ws = Self { dir, url: format!("s3://{BUCKET}/{prefix}"), prefix };
        ws.ok(&["remote", "add", "lab", &ws.url]);
        ws
    }
    fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
    fn cmd(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mmots"));
        c.current_dir(self.dir.path())
            .args(args)
            .env("MMOTS_REMOTES", self.path("remotes.yaml"))
            .env_remove("MMOTS_STORE")
            .env_remove("MMOTS_REGISTRY")
            .env_remove("MMOTS_TEST_PAUSE");
        for (k, v) in server().as_ref().unwrap() {
            c.env(k, v);
        }
        c
    }
    fn run(&self, args: &[&str]) -> Output {
        self.cmd(args).output().unwrap()
    }
    fn ok(&self, args: &[&str]) -> String {
        let o = self.run(args);
        let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(o.status.success(), "mmots {args:?} failed:\n{out}\n{err}");
        out.into_owned()
    }
    fn fails(&self, args: &[&str]) -> String {
        let o = self.run(args);
        let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(!o.status.success(), "mmots {args:?} should have failed:\n{out}\n{err}");
        err.into_owned()
    }
    fn spawn(&self, args: &[&str], pause: bool) -> Child {
        let mut c = self.cmd(args);
        if pause {
            c.env("MMOTS_TEST_PAUSE", "manifest");
        }
        c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
    }
    /// Replace the object `rel` under this workspace's prefix with `bytes`, behind mmots's
    /// back (through the server's filer).
    fn tamper(&self, rel: &str, bytes: &[u8]) {
        let url = format!("{}/buckets/{BUCKET}/{}/{rel}", var("MMOTS_S3_FILER"), self.prefix);
        let code = "import sys, urllib.request as u; \
                    u.urlopen(u.Request(sys.argv[1], data=sys.stdin.buffer.read(), method='PUT'))";
        let mut p = Command::new("python3").args(["-c", code, &url]).stdin(Stdio::piped()).spawn().unwrap();
        use std::io::Write;
        p.stdin.take().unwrap().write_all(bytes).unwrap();
        assert!(p.wait().unwrap().success(), "could not tamper with {url}");
    }
}

/// The store and registry flags of a named pair of folders in the workspace.
fn places<'a>(store: &'a str, reg: &'a str) -> [&'a str; 4] {
    ["--store", store, "--registry", reg]
}

fn with<'a>(args: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    args.iter().chain(more).copied().collect()
}

/// (name, sha256, size) of every file of data set `id`.
fn blob_shas(ws: &Ws, reg: &str, id: &str) -> Vec<(String, String, u64)> {
    let show = ws.ok(&["datasets", "show", id, "--registry", reg]);
    let m: serde_json::Value = serde_json::from_str(&show).unwrap();
    m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (f["name"].as_str().unwrap().into(), f["sha256"].as_str().unwrap().into(), f["size"].as_u64().unwrap())
        })
        .collect()
}

#[test]
fn a_data_set_pushed_then_pulled_into_a_fresh_registry_is_the_same_and_pyarrow_reads_it() {
    let Some(()) = up() else { return };
    let ws = Ws::new("roundtrip");
    let a = places("a", "reg-a");
    ws.ok(&with(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"], &a));
    let content = blob_shas(&ws, "reg-a", "smoke-scripted@1");

    let dry = ws.ok(&with(&["datasets", "push", "smoke-scripted", "lab", "--dry-run"], &a));
    // Two files: data.parquet and dataset.json.
    assert!(dry.contains("would send 2 file(s)") && dry.contains("would publish it"), "{dry}");
    assert!(ws.ok(&["datasets", "list", "--remote", "lab"]).contains("no data sets"), "a dry run moved something");

    let first = ws.ok(&with(&["datasets", "push", "smoke-scripted", "lab"], &a));
    assert!(first.contains("sent 2 file(s)") && first.contains("published"), "{first}");
    let again = ws.ok(&with(&["datasets", "push", "smoke-scripted@1", "lab"], &a));
    assert!(again.contains("sent 0 file(s)") && again.contains("already has it"), "{again}");
    // The same content under another name costs no upload.
    let renamed = ws.ok(&with(&["datasets", "push", "smoke-scripted", "lab", "--as", "shared-scripted@4"], &a));
    assert!(
        renamed.contains("shared-scripted@4") && renamed.contains("sent 0 file(s), 0.00 MiB (2 already there)"),
        "{renamed}"
    );
    let listed = ws.ok(&["datasets", "list", "--remote", "lab"]);
    assert!(listed.contains("smoke-scripted@1") && listed.contains("shared-scripted@4"), "{listed}");

    // Into a fresh store and registry: verified, registered, readable.
    let b = places("b", "reg-b");
    let dry = ws.ok(&with(&["datasets", "pull", "smoke-scripted@1", "lab", "--dry-run"], &b));
    assert!(dry.contains("would receive 2 file(s)"), "{dry}");
    assert!(!ws.ok(&["datasets", "list", "--registry", "reg-b"]).contains("smoke-scripted"));
    let pulled = ws.ok(&with(&["datasets", "pull", "smoke-scripted", "lab"], &b));
    assert!(pulled.contains("received 2 file(s)") && pulled.contains("registered"), "{pulled}");
    assert_eq!(blob_shas(&ws, "reg-b", "smoke-scripted@1"), content);
    ws.ok(&with(&["datasets", "verify", "smoke-scripted@1"], &b));
    ws.ok(&with(&["datasets", "export", "smoke-scripted@1", "out"], &b));
    let show: serde_json::Value =
        serde_json::from_str(&ws.ok(&["datasets", "show", "smoke-scripted@1", "--registry", "reg-b"])).unwrap();
    let python = std::env::var("MMOTS_PYTHON").unwrap_or_else(|_| var("MMOTS_SHARE_PYTHON"));
    let o = Command::new(python)
        .args(["-c", "import sys, pyarrow.parquet as pq; print(pq.read_table(sys.argv[1]).num_rows)"])
        .arg(ws.path("out/smoke-scripted-v1/data.parquet"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), show["rows"].to_string());
}

#[test]
fn a_version_on_the_remote_is_immutable_and_two_pushers_at_once_publish_it_once() {
    let Some(()) = up() else { return };
    let ws = Ws::new("immutable");
    let a = places("a", "reg-a");
    ws.ok(&with(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"], &a));
    // A second data set with other content: the smoke spec's full-profile rollout.
    ws.ok(&with(&["run", "smoke.yaml", "--quiet", "--only", "data"], &a));
    let list = ws.ok(&["datasets", "list", "--registry", "reg-a"]);
    assert!(list.contains("[1, 2]"), "two versions expected:\n{list}");

    // Two pushers of the same version at once: both succeed, one publishes.
    let kids: Vec<Child> =
        (0..2).map(|_| ws.spawn(&with(&["datasets", "push", "smoke-scripted@1", "lab"], &a), false)).collect();
    let outs: Vec<Output> = kids.into_iter().map(|k| k.wait_with_output().unwrap()).collect();
    for o in &outs {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let published = outs.iter().filter(|o| String::from_utf8_lossy(&o.stdout).contains("; published")).count();
    assert_eq!(
        published,
        1,
        "{:?}",
        outs.iter().map(|o| String::from_utf8_lossy(&o.stdout).into_owned()).collect::<Vec<_>>()
    );

    // Other content under that name and version is refused, with the next free version.
    let err = ws.fails(&with(&["datasets", "push", "smoke-scripted@2", "lab", "--as", "smoke-scripted@1"], &a));
    assert!(err.contains("versions are immutable") && err.contains("--as smoke-scripted@2"), "{err}");
    ws.ok(&with(&["datasets", "push", "smoke-scripted@2", "lab"], &a));
    let err = ws.fails(&with(&["datasets", "push", "smoke-scripted@1", "lab", "--as", "smoke-scripted@2"], &a));
    assert!(err.contains("--as smoke-scripted@3"), "{err}");
}

#[test]
fn bad_credentials_a_missing_bucket_and_an_unreachable_endpoint_fail_clearly_and_soon() {
    let Some(()) = up() else { return };
    let ws = Ws::new("faults");
    let a = places("a", "reg-a");
    ws.ok(&with(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"], &a));
    let push = with(&["datasets", "push", "smoke-scripted", "lab"], &a);

    let o = ws.cmd(&push).env("AWS_SECRET_ACCESS_KEY", "wrong").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("remote lab") && err.contains("access denied"), "{err}");

    let o = ws.cmd(&push).env_remove("AWS_SECRET_ACCESS_KEY").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("no credentials"), "{err}");

    let o = ws.cmd(&with(&["datasets", "push", "smoke-scripted", "s3://no-such-bucket-mmots/x"], &a)).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("bucket 'no-such-bucket-mmots' does not exist"), "{err}");

    let t = Instant::now();
    let o = ws.cmd(&push).env("AWS_ENDPOINT_URL", "http://127.0.0.1:9").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("cannot reach http://127.0.0.1:9"), "{err}");
    assert!(t.elapsed() < Duration::from_secs(20), "an unreachable endpoint took {:?}", t.elapsed());

    // A remotes file that names a secret is refused with its key path.
    std::fs::write(ws.path("remotes.yaml"), "remotes:\n  lab:\n    url: s3://b\n    secret_access_key: S\n").unwrap();
    let err = ws.fails(&push);
    assert!(
        err.contains("remotes.yaml") && err.contains("secret_access_key") && err.contains("never from this file"),
        "{err}"
    );
    // Nothing reached the remote in all this.
    std::fs::remove_file(ws.path("remotes.yaml")).unwrap();
    assert!(ws.ok(&["datasets", "list", "--remote", &ws.url]).contains("no data sets"));
}

#[test]
fn a_tampered_or_truncated_blob_is_refused_and_a_killed_push_completes_on_rerun() {
    let Some(()) = up() else { return };
    let ws = Ws::new("tamper");
    let a = places("a", "reg-a");
    ws.ok(&with(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"], &a));
    let (_, sha, size) =
        blob_shas(&ws, "reg-a", "smoke-scripted@1").into_iter().find(|(n, _, _)| n == "data.parquet").unwrap();

    // Killed after its blob, before its manifest: the remote has no data set.
    let mut child = ws.spawn(&with(&["datasets", "push", "smoke-scripted", "lab"], &a), true);
    let mut err = child.stderr.take().unwrap();
    let mut seen = String::new();
    let t = Instant::now();
    while !seen.contains("paused before publishing") {
        use std::io::Read;
        let mut buf = [0u8; 256];
        let n = err.read(&mut buf).unwrap();
        assert!(n > 0 && t.elapsed() < Duration::from_secs(60), "the push ended before its pause:\n{seen}");
        seen.push_str(&String::from_utf8_lossy(&buf[..n]));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(ws.ok(&["datasets", "list", "--remote", "lab"]).contains("no data sets"));
    let err = ws.fails(&with(&["datasets", "pull", "smoke-scripted", "lab"], &places("b", "reg-b")));
    assert!(err.contains("no data set 'smoke-scripted' on the remote"), "{err}");
    // The rerun finds the blob there and publishes the manifest.
    let rerun = ws.ok(&with(&["datasets", "push", "smoke-scripted", "lab"], &a));
    assert!(
        rerun.contains("sent 0 file(s)") && rerun.contains("2 already there") && rerun.contains("published"),
        "{rerun}"
    );

    let rel = format!("blobs/{sha}");
    let original = std::fs::read(ws.path(&format!("a/blobs/{}/{sha}", &sha[..2]))).unwrap();
    assert_eq!(original.len() as u64, size);
    for (what, bytes) in [
        ("tampered", {
            let mut b = original.clone();
            b[size as usize / 2] ^= 0xff;
            b
        }),
        ("truncated", original[..original.len() / 2].to_vec()),
    ] {
        ws.tamper(&rel, &bytes);
        let c = places("c", "reg-c");
        let err = ws.fails(&with(&["datasets", "pull", "smoke-scripted", "lab"], &c));
        assert!(err.contains(&rel) && err.contains("corrupt") && err.contains("nothing was stored"), "{what}: {err}");
        assert!(!ws.ok(&["datasets", "list", "--registry", "reg-c"]).contains("smoke-scripted"), "{what}: registered");
        let leftovers: Vec<_> = std::fs::read_dir(ws.path("c/tmp")).unwrap().flatten().collect();
        assert!(leftovers.is_empty(), "{what}: left {leftovers:?}");
        assert!(!ws.path(&format!("c/blobs/{}/{sha}", &sha[..2])).exists(), "{what}: a bad blob entered the store");
    }
    ws.tamper(&rel, &original);
    ws.ok(&with(&["datasets", "pull", "smoke-scripted", "lab"], &places("c", "reg-c")));
}

/// The lockfile of `spec` in the workspace.
fn lockfile(ws: &Ws, spec: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(ws.path(&spec.replace(".yaml", ".lock"))).unwrap();
    let mut v: serde_json::Value = serde_yaml::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("made_on");
    v
}

#[test]
fn a_fresh_store_with_the_remote_cache_regenerates_the_report_without_training() {
    let Some(()) = up() else { return };
    let ws = Ws::new("cache");
    ws.ok(&[
        "run",
        "tiny.yaml",
        "--quiet",
        "--store",
        "a",
        "--registry",
        "reg-a",
        "--reports",
        "rep-a",
        "--remote",
        "lab",
        "--push",
    ]);
    let lock_a = lockfile(&ws, "tiny.yaml");
    let report_a = std::fs::read(ws.path("rep-a/tiny/report.md")).unwrap();

    let out =
        ws.ok(&["run", "tiny.yaml", "--store", "b", "--registry", "reg-b", "--reports", "rep-b", "--remote", "lab"]);
    let summary = out.lines().find(|l| l.contains(" ran, ")).unwrap_or_default();
    assert!(summary.starts_with("0 ran, 0 cached,") && summary.contains("(2 fetched)"), "{out}");
    assert_eq!(std::fs::read(ws.path("rep-b/tiny/report.md")).unwrap(), report_a);
    assert_eq!(lockfile(&ws, "tiny.yaml"), lock_a);
    // The data set came down (it is registered); the training did not.
    ws.ok(&["datasets", "verify", "tiny-expert", "--store", "b", "--registry", "reg-b"]);
    let train_key = lock_a["instances"].as_array().unwrap().iter().find(|i| i["id"] == "train").unwrap()["key"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(!ws.path(&format!("b/actions/{train_key}.json")).exists(), "the training was downloaded");
    assert!(out.contains("train") && out.contains("on the remote (not downloaded"), "{out}");

    // `store pull` brings the whole spec; a run without the remote then computes nothing.
    let dry = ws.ok(&["store", "pull", "tiny.yaml", "lab", "--store", "c", "--dry-run"]);
    assert!(dry.contains("would fetch"), "{dry}");
    ws.ok(&["store", "pull", "tiny.yaml", "lab", "--store", "c"]);
    let warm = ws.ok(&["run", "tiny.yaml", "--store", "c", "--registry", "reg-c", "--reports", "rep-c"]);
    assert!(warm.lines().any(|l| l.starts_with("0 ran, ")), "{warm}");
    let pushed = ws.ok(&["store", "push", "tiny.yaml", "lab", "--store", "c"]);
    assert!(pushed.contains("pushed 0 artifact(s)"), "{pushed}");

    // A damaged artifact on the remote is not used: the report is computed here, the same.
    let report_key = lock_a["instances"].as_array().unwrap().iter().find(|i| i["id"] == "report").unwrap();
    let sha = report_key["outputs"]["report.md"]["sha256"].as_str().unwrap();
    ws.tamper(&format!("blobs/{sha}"), b"not the report");
    let out =
        ws.ok(&["run", "tiny.yaml", "--store", "d", "--registry", "reg-d", "--reports", "rep-d", "--remote", "lab"]);
    assert!(out.lines().any(|l| l.starts_with("1 ran, ")), "{out}");
    assert_eq!(std::fs::read(ws.path("rep-d/tiny/report.md")).unwrap(), report_a);
}

#[test]
fn a_minari_export_loads_in_minari_matches_the_parquet_and_imports_back_byte_for_byte() {
    let Some(()) = up() else { return };
    let ws = Ws::new("minari");
    let a = places("a", "reg-a");
    ws.ok(&with(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"], &a));
    let out = ws.ok(&with(&["datasets", "export", "smoke-scripted", "minari", "--format", "minari"], &a));
    assert!(out.contains("mmots/smoke-scripted-pursuer-v1") && out.contains("mmots/smoke-scripted-evader-v1"), "{out}");
    ws.ok(&with(&["datasets", "export", "smoke-scripted", "folder"], &a));
    let check = r#"
import sys
import numpy as np, pyarrow.parquet as pq, minari
rows = pq.read_table(sys.argv[1]).to_pylist()
for role in ("pursuer", "evader"):
    d = minari.load_dataset(f"mmots/smoke-scripted-{role}-v1")
    vehicles = {}
    for r in rows:
        if r["role"] == role:
            vehicles.setdefault((r["episode"], r["agent"]), []).append(r)
    keys = sorted(vehicles)
    assert d.total_episodes == len(keys), (d.total_episodes, len(keys))
    assert d.total_steps == sum(len(v) for v in vehicles.values())
    assert d.observation_space.shape == (len(vehicles[keys[0]][0]["obs"]),), d.observation_space
    assert d.action_space.shape == (2,) and d.action_space.dtype == np.float64
    metas = list(d.storage.get_episode_metadata(range(d.total_episodes)))
    for ep, meta, key in zip(d.iterate_episodes(), metas, keys):
        v = vehicles[key]
        assert (meta["mmots_game"], meta["mmots_vehicle"]) == key, (meta, key)
        assert len(ep.observations) == len(v) + 1 and len(ep.actions) == len(v)
        assert ep.rewards.sum() == sum(r["reward"] for r in v) or abs(ep.rewards.sum() - sum(r["reward"] for r in v)) < 1e-9
        assert list(ep.terminations) == [r["terminated"] for r in v]
        assert list(ep.truncations) == [r["truncated"] for r in v]
        assert ep.terminations[-1] or ep.truncations[-1]
        assert np.array_equal(ep.observations[:-1], np.array([r["obs"] for r in v], dtype=np.float32))
        assert np.array_equal(ep.observations[-1], np.array(v[-1]["final_obs"], dtype=np.float32))
        assert np.array_equal(ep.actions, np.array([[r["action_v"], r["action_w"]] for r in v]))
    print(role, d.total_episodes, d.total_steps)
"#;
    let python = var("MMOTS_SHARE_PYTHON");
    let o = Command::new(&python)
        .args(["-c", check])
        .arg(ws.path("folder/smoke-scripted-v1/data.parquet"))
        .env("MINARI_DATASETS_PATH", ws.path("minari"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains("pursuer ") && printed.contains("evader "), "{printed}");

    // The guide's lines, on this data set.
    let readme = std::fs::read_to_string(root().join("docs/guide.md")).unwrap();
    let block = readme
        .split("```python\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .find(|b| b.contains("minari.load_dataset"))
        .expect("the guide shows how to load a Minari export")
        .replace("quick-expert", "smoke-scripted");
    assert_eq!(block.lines().count(), 3, "three lines:\n{block}");
    let check = format!("{block}assert len(obs) == len(act) == len(rew) == len(term) == len(trunc) == {}\n", {
        let m: serde_json::Value =
            serde_json::from_str(&ws.ok(&["datasets", "show", "smoke-scripted@1", "--registry", "reg-a"])).unwrap();
        let rows = m["rows"].as_u64().unwrap();
        // The pursuers' rows: all but the evader's (one per game step it was in the game).
        let o = Command::new(&python)
            .args(["-c", "import sys, pyarrow.parquet as pq, pyarrow.compute as pc; t = pq.read_table(sys.argv[1]); print(pc.sum(pc.equal(t['role'], 'pursuer')).as_py())"])
            .arg(ws.path("folder/smoke-scripted-v1/data.parquet"))
            .output()
            .unwrap();
        let pursuer_rows: u64 = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
        assert!(pursuer_rows < rows);
        pursuer_rows
    });
    let o = Command::new(&python).args(["-c", &check]).env("MINARI_DATASETS_PATH", ws.path("minari")).output().unwrap();
    assert!(o.status.success(), "the guide's lines failed:\n{check}\n{}", String::from_utf8_lossy(&o.stderr));

    // Back into a fresh registry: the same content, so the same data set.
    let b = places("b", "reg-b");
    let out = ws.ok(&with(&["datasets", "import", "minari", "--format", "minari"], &b));
    assert!(out.contains("imported smoke-scripted@1"), "{out}");
    assert_eq!(blob_shas(&ws, "reg-b", "smoke-scripted@1"), blob_shas(&ws, "reg-a", "smoke-scripted@1"));
    // A changed episode is refused, and nothing is registered.
    let ep = ws.path("minari/mmots/smoke-scripted-pursuer-v1/data/0/metadata.json");
    let mut m: serde_json::Value = serde_json::from_slice(&std::fs::read(&ep).unwrap()).unwrap();
    m["mmots_vehicle"] = serde_json::json!(1);
    std::fs::write(&ep, serde_json::to_vec(&m).unwrap()).unwrap();
    let err = ws.fails(&with(&["datasets", "import", "minari", "--format", "minari"], &places("c", "reg-c")));
    assert!(err.contains("is not the one exported"), "{err}");
    assert!(!ws.ok(&["datasets", "list", "--registry", "reg-c"]).contains("smoke-scripted"));
}

#[test]
fn a_folder_remote_serves_data_sets_and_artifacts_without_a_server() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("experiments/smoke.yaml"), dir.path().join("smoke.yaml")).unwrap();
    let shared = dir.path().join("shared");
    let url = format!("file://{}", shared.display());
    let run = |args: &[&str]| -> Output {
        Command::new(env!("CARGO_BIN_EXE_mmots"))
            .current_dir(dir.path())
            .args(args)
            .env("MMOTS_REMOTES", dir.path().join("remotes.yaml"))
            .env_remove("MMOTS_STORE")
            .env_remove("MMOTS_REGISTRY")
            .output()
            .unwrap()
    };
    let ok = |args: &[&str]| -> String {
        let o = run(args);
        assert!(o.status.success(), "mmots {args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let err = String::from_utf8_lossy(&run(&["remote", "add", "disk", "file://relative/x"]).stderr).into_owned();
    assert!(err.contains("file:///absolute/path"), "{err}");
    ok(&["remote", "add", "disk", &url]);
    let missing = String::from_utf8_lossy(&run(&["datasets", "list", "--remote", "disk"]).stderr).into_owned();
    assert!(missing.contains("does not exist (create it first)"), "{missing}");
    std::fs::create_dir(&shared).unwrap();
    ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet", "--store", "a", "--registry", "reg-a"]);
    assert!(ok(&["datasets", "push", "smoke-scripted", "disk", "--store", "a", "--registry", "reg-a"])
        .contains("published"));
    assert!(ok(&["remote", "list"]).contains(&url));
    ok(&["datasets", "pull", "smoke-scripted@1", "disk", "--store", "b", "--registry", "reg-b"]);
    ok(&["datasets", "verify", "smoke-scripted@1", "--store", "b", "--registry", "reg-b"]);
    let pushed = ok(&["store", "push", "smoke.yaml", "disk", "--profile", "tiny", "--store", "a"]);
    assert!(pushed.contains("pushed 10 artifact(s)"), "{pushed}");
    let out =
        ok(&["run", "smoke.yaml", "--profile", "tiny", "--store", "c", "--registry", "reg-c", "--remote", "disk"]);
    assert!(out.lines().any(|l| l.starts_with("0 ran, 0 cached, 10 on the remote")), "{out}");
    ok(&["remote", "remove", "disk"]);
    assert!(ok(&["remote", "list"]).contains("no remotes"));
}
