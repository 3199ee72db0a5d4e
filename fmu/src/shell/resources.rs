//! The FMU's resources: the directory of the host's `fmuResourceLocation` URI (FMI 2.0 §2.1.6)
//! and how a file parameter names a file (a name in that directory, an absolute path, a `file:`
//! URI).

use super::logging::Logger;
use std::path::{Path, PathBuf};

/// Where resources live, from the host's `fmuResourceLocation` URI (FMI 2.0 §2.1.6):
/// `file:///abs`, `file:/abs`, `file://localhost/abs` or a bare absolute path; percent-escapes
/// are decoded. Any other scheme or a relative path is an error.
pub fn resource_dir_from_uri(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        if r.starts_with('/') {
            r
        } else if let Some(r) = r.strip_prefix("localhost") {
            r
        } else {
            return Err(format!(
                "resource location '{uri}': only local file URIs are supported"
            ));
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else if uri.starts_with('/') {
        uri
    } else {
        return Err(format!("resource location '{uri}' is not a file: URI"));
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            match hex {
                Some(b) => {
                    out.push(b);
                    i += 3;
                    continue;
                }
                None => return Err(format!("resource location '{uri}': bad percent-escape")),
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let path = String::from_utf8(out)
        .map_err(|_| format!("resource location '{uri}' is not UTF-8 after decoding"))?;
    if !path.starts_with('/') {
        return Err(format!("resource location '{uri}' is not an absolute path"));
    }
    Ok(PathBuf::from(path))
}

/// The resource directory of an instance, if the host gave a usable one.
#[derive(Clone, Debug, Default)]
pub struct Resources {
    dir: Option<PathBuf>,
}

impl Resources {
    /// The resources at fmi2Instantiate's `fmuResourceLocation`, logging where they are (or a
    /// warning when the location is not usable: files then need an absolute path).
    pub fn at(location: Option<&str>, log: &Logger) -> Resources {
        match location {
            None | Some("") => {
                log.event(
                    "no fmuResourceLocation given: files named by parameters need an absolute path",
                );
                Resources::default()
            }
            Some(uri) => match resource_dir_from_uri(uri) {
                Ok(dir) => {
                    log.event(&format!("resources at {}", dir.display()));
                    Resources { dir: Some(dir) }
                }
                Err(e) => {
                    log.warning(&format!(
                        "{e}; files named by parameters need an absolute path"
                    ));
                    Resources::default()
                }
            },
        }
    }

    /// The resource directory, if the host gave a usable one.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// The file a parameter names: a `file:` URI, an absolute path, or a path relative to the
    /// resource directory (an error without one).
    pub fn path(&self, name: &str) -> Result<PathBuf, String> {
        if name.starts_with("file:") {
            return resource_dir_from_uri(name);
        }
        let p = Path::new(name);
        if p.is_absolute() {
            return Ok(p.to_path_buf());
        }
        match &self.dir {
            Some(d) => Ok(d.join(p)),
            None => Err(format!("'{name}' is relative but the host gave no usable fmuResourceLocation; use an absolute path")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_dir_from_uri("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(
            resource_dir_from_uri("file:/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert_eq!(
            resource_dir_from_uri("file://localhost/tmp/x/").unwrap(),
            PathBuf::from("/tmp/x/")
        );
        assert_eq!(
            resource_dir_from_uri("/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert!(resource_dir_from_uri("http://example.com/x").is_err());
        assert!(resource_dir_from_uri("file://server/share").is_err());
        assert!(resource_dir_from_uri("file:///tmp/%zz").is_err());
        assert!(resource_dir_from_uri("file:relative").is_err());
    }
}
