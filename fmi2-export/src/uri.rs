//! `fmuResourceLocation` → a local directory.

use std::path::PathBuf;

/// Converts a `file:` URI (with or without authority, percent-encoded) to a path.
pub fn resource_dir(uri: &str) -> Result<PathBuf, String> {
    let url = url::Url::parse(uri).map_err(|e| format!("{uri:?} is not a URI: {e}"))?;
    if url.scheme() != "file" {
        return Err(format!("{uri:?}: only file: URIs are supported"));
    }
    match url.host_str() {
        None | Some("") | Some("localhost") => {}
        Some(h) => return Err(format!("{uri:?}: remote host {h:?} is not supported")),
    }
    url.to_file_path()
        .map_err(|()| format!("{uri:?} does not name a local path"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_and_without_authority() {
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(
            resource_dir("file:/tmp/x/resources/").unwrap(),
            PathBuf::from("/tmp/x/resources/")
        );
        assert_eq!(
            resource_dir("file://localhost/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
    }

    #[test]
    fn rejects_other_schemes_and_hosts() {
        assert!(resource_dir("http://example.org/r").is_err());
        assert!(resource_dir("file://server/share").is_err());
        assert!(resource_dir("not a uri").is_err());
    }
}
