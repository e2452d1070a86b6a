//! Remotes of the artifact store and the data-set registry, on S3-compatible storage or a
//! folder, through the `object_store` crate. A remote holds, under its prefix:
//!
//! - `blobs/<sha256>`: content-addressed files, shared by data sets and artifacts, uploaded
//!   once (a conditional create: a blob already there is never rewritten);
//! - `datasets/<name>/v<N>.json`: one manifest per data-set version, in the registry's format,
//!   published after its blobs with a conditional create, so a version is immutable and a
//!   reader never sees one half-pushed;
//! - `actions/<key>.json`: the artifact cache, one store manifest per stage key, published
//!   after its blobs the same way.
//!
//! Every download is hashed as it arrives and checked against the sha256 and size its manifest
//! records before it enters the local store. An unreachable endpoint fails within about ten
//! seconds (connect timeout 3 s, 3 retries within 8 s).

pub mod cache;
pub mod config;
pub mod datasets;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use bytes::Bytes;
use futures::StreamExt;
use object_store::path::Path as ObjPath;
use object_store::{ObjectStore, ObjectStoreExt, PutMode, PutOptions, PutPayload};
use sha2::{Digest, Sha256};

pub use config::{RemoteSpec, Remotes};

/// Errors of remotes.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The remotes file or a remote's settings are wrong.
    #[error("{path}: {message}")]
    Config {
        /// The remotes file.
        path: PathBuf,
        /// What is wrong, with the key path.
        message: String,
    },
    /// The remote refused or could not be reached.
    #[error("remote {remote}: {message}")]
    Remote {
        /// The remote, as named.
        remote: String,
        /// What happened.
        message: String,
    },
    /// One object of the remote is wrong or refused.
    #[error("remote {remote}: {object}: {message}")]
    Object {
        /// The remote, as named.
        remote: String,
        /// The object's path on the remote.
        object: String,
        /// What is wrong.
        message: String,
    },
    /// The local store or registry.
    #[error(transparent)]
    Pipeline(#[from] mmots_pipeline::Error),
    /// Local file-system trouble, with the path.
    #[error("{path}: {cause}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The cause (written into the message, and so not a `source`: a chain printed whole
        /// would say it twice).
        cause: std::io::Error,
    },
}

/// Result with this crate's error.
pub type Result<T> = std::result::Result<T, Error>;

/// Whether a conditional create made the object or found one there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Created {
    /// This call wrote it.
    Written,
    /// An object was already at that path (another writer's, or an earlier run's).
    Existed,
}

/// An open remote.
pub struct Remote {
    label: String,
    url: String,
    endpoint: Option<String>,
    bucket: Option<String>,
    store: Arc<dyn ObjectStore>,
    prefix: Option<ObjPath>,
    rt: tokio::runtime::Runtime,
}

impl std::fmt::Debug for Remote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Remote").field("label", &self.label).field("url", &self.url).finish()
    }
}

/// Files above this size go up in parts.
const MULTIPART_BYTES: u64 = 64 << 20;

impl Remote {
    /// Open the remote `spec`, named `label` in messages. Credentials of an S3 remote come
    /// from `AWS_ACCESS_KEY_ID` and `AWS_SECRET_ACCESS_KEY` (missing ones are an error here,
    /// not a slow lookup of instance metadata); the endpoint from the spec, else
    /// `AWS_ENDPOINT_URL`. A folder remote's folder must exist. Nothing is sent yet: see
    /// [`Remote::check`].
    pub fn open(label: &str, spec: &RemoteSpec) -> Result<Self> {
        let err = |m: String| Error::Remote { remote: label.to_string(), message: m };
        config::check_url(&spec.url).map_err(err)?;
        let url = url::Url::parse(&spec.url).expect("checked");
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| err(format!("cannot start the I/O runtime: {e}")))?;
        let mut endpoint = None;
        let mut bucket = None;
        let (store, prefix): (Arc<dyn ObjectStore>, String) = match url.scheme() {
            "s3" => {
                let b = url.host_str().unwrap_or_default().to_string();
                let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
                if var("AWS_ACCESS_KEY_ID").is_none() || var("AWS_SECRET_ACCESS_KEY").is_none() {
                    return Err(err(
                        "no credentials: set AWS_ACCESS_KEY_ID and AWS_SECRET_ACCESS_KEY (for the local test \
                         server: eval \"$(scripts/s3 env)\")"
                            .into(),
                    ));
                }
                endpoint = spec.endpoint.clone().or_else(|| var("AWS_ENDPOINT_URL"));
                let allow_http = endpoint.as_deref().is_some_and(|e| e.starts_with("http://"))
                    || var("AWS_ALLOW_HTTP").is_some_and(|v| v == "true");
                let retry = object_store::RetryConfig {
                    backoff: object_store::BackoffConfig {
                        init_backoff: Duration::from_millis(200),
                        max_backoff: Duration::from_secs(2),
                        base: 2.0,
                    },
                    max_retries: 3,
                    retry_timeout: Duration::from_secs(8),
                };
                let options = object_store::ClientOptions::new()
                    .with_connect_timeout(Duration::from_secs(3))
                    .with_timeout(Duration::from_secs(300));
                let mut builder = object_store::aws::AmazonS3Builder::from_env()
                    .with_bucket_name(&b)
                    .with_retry(retry)
                    .with_client_options(options)
                    .with_allow_http(allow_http)
                    .with_region(
                        spec.region.clone().or_else(|| var("AWS_REGION")).unwrap_or_else(|| "us-east-1".into()),
                    );
                if let Some(e) = &endpoint {
                    builder = builder.with_endpoint(e);
                }
                let s = builder.build().map_err(|e| err(format!("cannot configure the S3 client: {e}")))?;
                bucket = Some(b);
                (Arc::new(s), url.path().trim_matches('/').to_string())
            }
            _ => {
                let dir = PathBuf::from(url.path());
                if !dir.is_dir() {
                    return Err(err(format!("folder {} does not exist (create it first)", dir.display())));
                }
                let s = object_store::local::LocalFileSystem::new_with_prefix(&dir)
                    .map_err(|e| err(format!("cannot open folder {}: {e}", dir.display())))?;
                (Arc::new(s), String::new())
            }
        };
        let prefix = (!prefix.is_empty()).then(|| ObjPath::from(prefix));
        Ok(Self { label: label.to_string(), url: spec.url.clone(), endpoint, bucket, store, prefix, rt })
    }

    /// The remote as named.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// Its URL.
    pub fn url(&self) -> &str {
        &self.url
    }

    fn path(&self, rel: &str) -> ObjPath {
        match &self.prefix {
            Some(p) => ObjPath::from(format!("{p}/{rel}")),
            None => ObjPath::from(rel),
        }
    }

    fn rel(&self, full: &ObjPath) -> String {
        let s = full.as_ref();
        match &self.prefix {
            Some(p) => s.strip_prefix(&format!("{p}/")).unwrap_or(s).to_string(),
            None => s.to_string(),
        }
    }

    /// A readable message for an error of the client, with what to do about it.
    fn explain(&self, e: &object_store::Error) -> String {
        // The chain repeats each cause inside its parent's text: match on all of it, show the
        // innermost cause (without an XML body) and the request.
        let mut chain = e.to_string();
        let mut root = chain.clone();
        let mut src = std::error::Error::source(e);
        while let Some(c) = src {
            root = c.to_string();
            chain.push_str(&root);
            src = c.source();
        }
        let root = root.split(": <?xml").next().unwrap_or(&root).trim_end_matches([' ', ':']).to_string();
        let bucket = self.bucket.as_deref().unwrap_or("?");
        let endpoint = self.endpoint.as_deref().unwrap_or("the S3 endpoint");
        if chain.contains("NoSuchBucket") || chain.contains("bucket does not exist") {
            format!(
                "bucket '{bucket}' does not exist (create it first; for the local server: scripts/s3 bucket {bucket})"
            )
        } else if matches!(
            e,
            object_store::Error::Unauthenticated { .. } | object_store::Error::PermissionDenied { .. }
        ) || chain.contains("SignatureDoesNotMatch")
            || chain.contains("InvalidAccessKeyId")
            || chain.contains("AccessDenied")
            || chain.contains("403 Forbidden")
        {
            format!(
                "access denied: the credentials in AWS_ACCESS_KEY_ID / AWS_SECRET_ACCESS_KEY are wrong or may not \
                 use bucket '{bucket}' ({root})"
            )
        } else if chain.contains("error sending request") || chain.contains("timed out") || chain.contains("dns error")
        {
            format!("cannot reach {endpoint} (tried for up to 10 s): {root}")
        } else if chain.contains("404 Not Found") && chain.contains("list request") {
            format!("{endpoint} answered 404 to a listing of bucket '{bucket}': no such bucket, or not an S3 endpoint ({root})")
        } else {
            let top = e.to_string();
            if top.contains(&root) {
                top
            } else {
                format!("{top}: {root}")
            }
        }
    }

    fn object_err(&self, rel: &str, e: &object_store::Error) -> Error {
        Error::Object {
            remote: self.label.clone(),
            object: format!("{}/{rel}", self.url.trim_end_matches('/')),
            message: self.explain(e),
        }
    }

    /// An error about object `rel`.
    pub fn bad_object(&self, rel: &str, message: impl Into<String>) -> Error {
        Error::Object {
            remote: self.label.clone(),
            object: format!("{}/{rel}", self.url.trim_end_matches('/')),
            message: message.into(),
        }
    }

    /// One request that proves the remote answers and the credentials may list it; the errors
    /// say which of endpoint, bucket or credentials is wrong.
    pub fn check(&self) -> Result<()> {
        let p = self.prefix.clone();
        let store = self.store.clone();
        self.rt
            .block_on(async move { store.list_with_delimiter(p.as_ref()).await })
            .map(|_| ())
            .map_err(|e| Error::Remote { remote: self.label.clone(), message: self.explain(&e) })
    }

    /// The size of object `rel`, or `None` when there is none.
    pub fn head(&self, rel: &str) -> Result<Option<u64>> {
        let p = self.path(rel);
        match self.rt.block_on(self.store.head(&p)) {
            Ok(m) => Ok(Some(m.size)),
            Err(object_store::Error::NotFound { .. }) => Ok(None),
            Err(e) => Err(self.object_err(rel, &e)),
        }
    }

    /// The bytes of object `rel`, or `None` when there is none.
    pub fn get(&self, rel: &str) -> Result<Option<Bytes>> {
        let p = self.path(rel);
        let r = self.rt.block_on(async {
            let g = self.store.get(&p).await?;
            g.bytes().await
        });
        match r {
            Ok(b) => Ok(Some(b)),
            Err(object_store::Error::NotFound { .. }) => Ok(None),
            Err(e) => Err(self.object_err(rel, &e)),
        }
    }

    /// Create object `rel` with `bytes` unless one is there (conditional create).
    pub fn create(&self, rel: &str, bytes: Bytes) -> Result<Created> {
        let p = self.path(rel);
        let opts = PutOptions { mode: PutMode::Create, ..Default::default() };
        match self.rt.block_on(self.store.put_opts(&p, PutPayload::from(bytes), opts)) {
            Ok(_) => Ok(Created::Written),
            Err(object_store::Error::AlreadyExists { .. }) | Err(object_store::Error::Precondition { .. }) => {
                Ok(Created::Existed)
            }
            Err(e) => Err(self.object_err(rel, &e)),
        }
    }

    /// Upload the local file `file` as blob `sha` (of `size` bytes) unless the remote has it at
    /// that size; returns whether it was uploaded. Large files go up in parts.
    pub fn put_blob(&self, sha: &str, size: u64, file: &Path) -> Result<bool> {
        let rel = blob_rel(sha);
        match self.head(&rel)? {
            Some(s) if s == size => return Ok(false),
            Some(s) => {
                return Err(self.bad_object(
                    &rel,
                    format!("holds {s} bytes where the content of this name has {size}: a damaged blob; remove it"),
                ))
            }
            None => {}
        }
        if size <= MULTIPART_BYTES {
            let bytes = std::fs::read(file).map_err(|cause| Error::Io { path: file.to_path_buf(), cause })?;
            return Ok(self.create(&rel, Bytes::from(bytes))? == Created::Written);
        }
        let p = self.path(&rel);
        let store = self.store.clone();
        let file = file.to_path_buf();
        let r: std::result::Result<(), object_store::Error> = self.rt.block_on(async move {
            use std::io::Read;
            let upload = store.put_multipart(&p).await?;
            let mut w = object_store::WriteMultipart::new_with_chunk_size(upload, 16 << 20);
            let mut f = std::fs::File::open(&file)
                .map_err(|e| object_store::Error::Generic { store: "local", source: Box::new(e) })?;
            let mut buf = vec![0u8; 8 << 20];
            loop {
                let n = f
                    .read(&mut buf)
                    .map_err(|e| object_store::Error::Generic { store: "local", source: Box::new(e) })?;
                if n == 0 {
                    break;
                }
                w.write(&buf[..n]);
            }
            w.finish().await.map(|_| ())
        });
        r.map_err(|e| self.object_err(&rel, &e))?;
        Ok(true)
    }

    /// Download blob `sha` to `dest`, hashing it as it arrives; an object whose content or
    /// size is not what its name and manifest say is an error, and `dest` is removed.
    pub fn get_blob(&self, sha: &str, size: u64, dest: &Path) -> Result<()> {
        let rel = blob_rel(sha);
        let p = self.path(&rel);
        let io = |cause| Error::Io { path: dest.to_path_buf(), cause };
        let mut f = std::fs::File::create(dest).map_err(io)?;
        let mut h = Sha256::new();
        let mut n = 0u64;
        let r: std::result::Result<std::result::Result<(), std::io::Error>, object_store::Error> =
            self.rt.block_on(async {
                let mut s = self.store.get(&p).await?.into_stream();
                while let Some(chunk) = s.next().await {
                    let chunk = chunk?;
                    h.update(&chunk);
                    n += chunk.len() as u64;
                    if let Err(e) = f.write_all(&chunk) {
                        return Ok(Err(e));
                    }
                }
                Ok(Ok(()))
            });
        let fail = |e: Error| {
            let _ = std::fs::remove_file(dest);
            Err(e)
        };
        match r {
            Err(object_store::Error::NotFound { .. }) => return fail(self.bad_object(&rel, "missing from the remote")),
            Err(e) => return fail(self.object_err(&rel, &e)),
            Ok(Err(e)) => return fail(io(e)),
            Ok(Ok(())) => {}
        }
        if let Err(e) = f.sync_all() {
            return fail(io(e));
        }
        let got = hex(&h.finalize());
        if got != sha || n != size {
            return fail(self.bad_object(
                &rel,
                format!(
                    "corrupt: expected sha256 {sha} ({size} bytes), received {got} ({n} bytes); nothing was stored"
                ),
            ));
        }
        Ok(())
    }

    /// The objects under `rel_prefix` (paths relative to the remote's prefix) with their sizes.
    pub fn list(&self, rel_prefix: &str) -> Result<Vec<(String, u64)>> {
        let p = self.path(rel_prefix.trim_end_matches('/'));
        let store = self.store.clone();
        let r: std::result::Result<Vec<object_store::ObjectMeta>, object_store::Error> =
            self.rt.block_on(async move { store.list(Some(&p)).collect::<Vec<_>>().await.into_iter().collect() });
        let mut out: Vec<(String, u64)> = r
            .map_err(|e| Error::Remote { remote: self.label.clone(), message: self.explain(&e) })?
            .into_iter()
            .map(|m| (self.rel(&m.location), m.size))
            .collect();
        out.sort();
        Ok(out)
    }

    /// Remove object `rel` (tests use it to damage a remote; nothing else deletes).
    pub fn delete(&self, rel: &str) -> Result<()> {
        let p = self.path(rel);
        self.rt.block_on(self.store.delete(&p)).map_err(|e| self.object_err(rel, &e))
    }

    /// Write object `rel` unconditionally (tests use it to damage a remote).
    pub fn overwrite(&self, rel: &str, bytes: Bytes) -> Result<()> {
        let p = self.path(rel);
        self.rt.block_on(self.store.put(&p, PutPayload::from(bytes))).map(|_| ()).map_err(|e| self.object_err(rel, &e))
    }
}

/// Where blob `sha` lives on a remote.
pub fn blob_rel(sha: &str) -> String {
    format!("blobs/{sha}")
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A place in the local store's `tmp/` for a download.
pub(crate) fn download_path(store: &mmots_pipeline::Store, sha: &str) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    store.root().join("tmp").join(format!(
        "download.{sha}.{}.{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// A test hook: with `MMOTS_TEST_PAUSE=manifest` a push stops (sleeps) after its blobs and
/// before its manifest, saying so on stderr, so that a test can kill it there.
pub(crate) fn test_pause(what: &str) {
    if std::env::var("MMOTS_TEST_PAUSE").is_ok_and(|v| v == what) {
        eprintln!("paused before publishing the {what} (MMOTS_TEST_PAUSE)");
        std::thread::sleep(Duration::from_secs(600));
    }
}
