//! Named remotes: a small YAML file (`mmots remote add|list|remove`), by default
//! `~/.config/mmots/remotes.yaml` (`$MMOTS_REMOTES` names another). It holds where a remote is,
//! never credentials: those come from the environment (`AWS_ACCESS_KEY_ID`,
//! `AWS_SECRET_ACCESS_KEY`, ...), as every S3 tool reads them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Environment variable naming the remotes file.
pub const REMOTES_ENV: &str = "MMOTS_REMOTES";

/// Where a remote is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemoteSpec {
    /// `s3://bucket/prefix` or `file:///absolute/path`.
    pub url: String,
    /// The S3 endpoint (an S3-compatible server's URL); `AWS_ENDPOINT_URL` when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub endpoint: Option<String>,
    /// The S3 region; `AWS_REGION` when absent, then us-east-1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<String>,
}

/// The remotes file.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Remotes {
    /// Remotes by name.
    #[serde(default)]
    pub remotes: BTreeMap<String, RemoteSpec>,
}

/// The remotes file: `$MMOTS_REMOTES`, else `$XDG_CONFIG_HOME/mmots/remotes.yaml`, else
/// `~/.config/mmots/remotes.yaml`.
pub fn default_path() -> PathBuf {
    if let Some(p) = std::env::var_os(REMOTES_ENV) {
        return PathBuf::from(p);
    }
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .unwrap_or_else(|| PathBuf::from("."));
    base.join("mmots").join("remotes.yaml")
}

fn config_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Config { path: path.to_path_buf(), message: message.into() }
}

/// Check a URL: `s3://bucket[/prefix]` or `file:///absolute/path`.
pub fn check_url(url: &str) -> std::result::Result<(), String> {
    let parsed = url::Url::parse(url).map_err(|e| format!("'{url}' is not a URL ({e})"))?;
    match parsed.scheme() {
        "s3" if parsed.host_str().is_some_and(|h| !h.is_empty()) => Ok(()),
        "s3" => Err(format!("'{url}' names no bucket: s3://BUCKET/prefix")),
        "file" if parsed.host_str().is_none_or(str::is_empty) && parsed.path().starts_with('/') => Ok(()),
        "file" => Err(format!("'{url}': a folder remote is file:///absolute/path")),
        other => Err(format!("'{url}': scheme '{other}' is not s3:// or file://")),
    }
}

fn check_name(name: &str) -> std::result::Result<(), String> {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        Ok(())
    } else {
        Err(format!("remote name '{name}': use letters, digits, '-' or '_'"))
    }
}

impl Remotes {
    /// Read the file at `path` (a missing file has no remotes). Unknown keys, a bad URL or a
    /// bad name are errors naming the file, the key path and the problem.
    pub fn read(path: &Path) -> Result<Self> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Self::default()),
            Err(e) => return Err(Error::Io { path: path.to_path_buf(), cause: e }),
        };
        let r: Remotes = serde_yaml::from_str(&text).map_err(|e| {
            let msg = e.to_string();
            let hint = if msg.contains("unknown field") && (msg.contains("key") || msg.contains("secret")) {
                " (credentials come from AWS_ACCESS_KEY_ID and AWS_SECRET_ACCESS_KEY, never from this file)"
            } else {
                ""
            };
            config_err(path, format!("{msg}{hint}"))
        })?;
        for (name, spec) in &r.remotes {
            check_name(name).map_err(|m| config_err(path, format!("remotes.{name}: {m}")))?;
            check_url(&spec.url).map_err(|m| config_err(path, format!("remotes.{name}.url: {m}")))?;
        }
        Ok(r)
    }

    /// Write the file atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let body = serde_yaml::to_string(self).expect("serialisable");
        let text = format!(
            "# mmots remotes (`mmots remote add|list|remove`). Credentials never go here: they come from\n\
             # AWS_ACCESS_KEY_ID and AWS_SECRET_ACCESS_KEY.\n{body}"
        );
        mmots_pipeline::store::write_atomic(dir, path, text.as_bytes())?;
        Ok(())
    }

    /// Add (or replace) `name`.
    pub fn add(&mut self, name: &str, spec: RemoteSpec) -> std::result::Result<(), String> {
        check_name(name)?;
        check_url(&spec.url)?;
        if let Some(e) = &spec.endpoint {
            let u = url::Url::parse(e).map_err(|err| format!("endpoint '{e}' is not a URL ({err})"))?;
            if !matches!(u.scheme(), "http" | "https") {
                return Err(format!("endpoint '{e}' is not http:// or https://"));
            }
        }
        self.remotes.insert(name.to_string(), spec);
        Ok(())
    }

    /// What a REMOTE argument names: a URL as it is, or a name of this file.
    pub fn resolve(&self, arg: &str, path: &Path) -> Result<(String, RemoteSpec)> {
        if arg.contains("://") {
            check_url(arg).map_err(|m| Error::Remote { remote: arg.into(), message: m })?;
            return Ok((arg.to_string(), RemoteSpec { url: arg.to_string(), endpoint: None, region: None }));
        }
        match self.remotes.get(arg) {
            Some(s) => Ok((arg.to_string(), s.clone())),
            None => Err(config_err(
                path,
                format!(
                    "no remote named '{arg}' (known: {}); a remote is a name from `mmots remote list` or a URL, \
                     s3://bucket/prefix or file:///path",
                    if self.remotes.is_empty() {
                        "none".to_string()
                    } else {
                        self.remotes.keys().cloned().collect::<Vec<_>>().join(", ")
                    }
                ),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_remotes_file_round_trips_and_refuses_credentials_and_bad_urls() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("remotes.yaml");
        let mut r = Remotes::read(&p).unwrap();
        assert!(r.remotes.is_empty());
        r.add(
            "lab",
            RemoteSpec { url: "s3://b/p".into(), endpoint: Some("http://127.0.0.1:8333".into()), region: None },
        )
        .unwrap();
        r.add("disk", RemoteSpec { url: "file:///tmp/x".into(), endpoint: None, region: None }).unwrap();
        assert!(r.add("bad name", RemoteSpec { url: "s3://b".into(), endpoint: None, region: None }).is_err());
        assert!(r.add("x", RemoteSpec { url: "http://b".into(), endpoint: None, region: None }).is_err());
        assert!(r.add("x", RemoteSpec { url: "file://relative".into(), endpoint: None, region: None }).is_err());
        r.write(&p).unwrap();
        let back = Remotes::read(&p).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.resolve("lab", &p).unwrap().1.url, "s3://b/p");
        assert_eq!(back.resolve("s3://other/q", &p).unwrap().1.url, "s3://other/q");
        let e = back.resolve("nope", &p).unwrap_err().to_string();
        assert!(e.contains("remotes.yaml") && e.contains("known: disk, lab"), "{e}");

        std::fs::write(&p, "remotes:\n  lab:\n    url: s3://b\n    secret_key: S\n").unwrap();
        let e = Remotes::read(&p).unwrap_err().to_string();
        assert!(e.contains("remotes.yaml") && e.contains("secret_key") && e.contains("never from this file"), "{e}");
        std::fs::write(&p, "remotes:\n  lab:\n    url: ftp://b\n").unwrap();
        let e = Remotes::read(&p).unwrap_err().to_string();
        assert!(e.contains("remotes.lab.url") && e.contains("ftp"), "{e}");
    }
}
